"""The fault campaign of issue 12 on the emulated robot's link (wmrfil.fil.faults between the
host and the firmware): for every fault the host either completes the track with the metrics of
the fault-free run, or says why it failed and host-tool exits non-zero; in every case the wheels
are at rest within 0.5 s of firmware time after the last valid host frame (measured from that
frame: the tick before the one that drained it). Native build for every fault; the STM32 image
under QEMU for echo, noise and silence (the link-level faults whose handling lives in the
firmware's decoder and supervisor; the others are host-side frame games, identical for both)."""
from __future__ import annotations

import re

import pytest

from wmrfil.cli import main
from wmrfil.fil.fault_campaign import run_faulty_track
from wmrfil.fil.faults import Fault
from wmrfil.track import TrackAborted, TrackSession

STOP_BOUND_S = 0.5
IAE_BOUND = 0.05  # relative to the fault-free run; the faults below leave it bit-identical today
STEPS = 80  # the 8 s circle

FAULTS = [
    Fault("echo"),
    Fault("noise", rate=100.0),
    Fault("noise", rate=1000.0),
    Fault("noise", rate=11520.0, between_frames=True),  # the line full of noise, none inside a frame
    Fault("drop", rate=0.3),
    Fault("duplicate", rate=0.3),
    Fault("delay", rate=0.3, delay_ticks=3),
    Fault("reorder", rate=0.3),
    Fault("partial", rate=0.3),
    Fault("silence", after_ticks=30),
    Fault("silence", after_ticks=30, echo=True),  # defect 3: the echo kept the wheels going 20 s
]
QEMU_FAULTS = [f for f in FAULTS if f.kind in ("echo", "silence") or (f.kind == "noise" and f.rate == 100.0)]
NAMES = lambda f: f"{f.kind}-{f.rate:g}" + ("-echo" if f.echo else "") + ("-gaps" if f.between_frames else "")  # noqa: E731


@pytest.fixture(scope="module")
def clean() -> dict:
    return {target: run_faulty_track(Fault("none"), target) for target in ("native", "qemu")}


def check(run, clean_run) -> None:
    assert run.stop_after_s <= STOP_BOUND_S + 1e-9, f"{run.fault}: wheels at rest {run.stop_after_s:.1f} s after"
    if run.failure:
        assert run.steps < STEPS and "robot" in run.failure, run.failure
    else:
        assert run.steps == STEPS
        assert run.metrics.iae == pytest.approx(clean_run.metrics.iae, rel=IAE_BOUND), run.fault
        assert run.metrics.final_error_m == pytest.approx(clean_run.metrics.final_error_m, abs=0.02)
    print(f"[fault {run.fault.kind} {run.fault.rate:g}] {'failed: ' + run.failure if run.failure else 'completed'}; "
          f"at rest {run.stop_after_s:.1f} s after the last valid host frame; host frames {run.counts.host_frames}, "
          f"intact {run.counts.forwarded_intact}, noise bytes {run.counts.noise_bytes}")


def test_the_fault_free_run_completes(clean) -> None:
    for target, run in clean.items():
        assert not run.failure and run.steps == STEPS, (target, run.failure)
        assert run.stop_after_s <= STOP_BOUND_S


@pytest.mark.parametrize("fault", FAULTS, ids=NAMES)
def test_native_fault(fault, clean) -> None:
    run = run_faulty_track(fault, "native")
    check(run, clean["native"])
    if fault.kind == "silence":
        assert "link timeout" in run.failure  # the host says why
    if fault.kind in ("echo", "drop", "duplicate", "reorder") or fault.between_frames:
        assert not run.failure, run.failure  # nothing is lost: the protocol absorbs these
    # and the host vanishing mid-path on top of the fault: the wheels stop within 0.5 s all the same
    gone = run_faulty_track(fault, "native", host_leaves_at=40)
    assert gone.failure and gone.steps < STEPS, gone.failure
    assert gone.stop_after_s <= STOP_BOUND_S + 1e-9, f"{fault}: host gone, at rest {gone.stop_after_s:.1f} s after"


@pytest.mark.parametrize("fault", QEMU_FAULTS, ids=NAMES)
def test_qemu_fault(fault, clean) -> None:
    run = run_faulty_track(fault, "qemu")
    check(run, clean["qemu"])


def test_host_tool_track_exits_non_zero_when_the_robot_stops_early(monkeypatch, capsys) -> None:
    """Defect 2: a run that stopped after 59 of 200 steps printed its metrics and exited 0."""
    run = run_faulty_track(Fault("silence", after_ticks=59), "native", duration=20.0)
    assert re.match(r"the robot stopped tracking after 6\d of 200 steps \(6\.\d of 20 s\): its link timeout",
                    run.failure), run.failure

    # host-tool track on that same abort (the CLI cannot inject faults): exit 1, the reason on stderr
    class Abort(TrackAborted):
        def __init__(self) -> None:
            Exception.__init__(self, run.failure)
            self.result = None

    def run_session(self, plan):
        raise Abort()
    monkeypatch.setattr(TrackSession, "run", run_session)
    assert main(["track", "circle", "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and run.failure in err
