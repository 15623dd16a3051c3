"""The fault campaign of issue 12 on the emulated robot's link (wmrfil.fil.faults between the
host and the firmware): for every fault, on the native build and on the STM32 image under QEMU,
the host either completes the track with the metrics of the fault-free run, or says why it failed
and host-tool exits non-zero; in every case the wheels are at rest within 0.5 s of firmware time
after the last valid host frame (measured from the instant the firmware took that frame in: the
tick before the one that drained it; docs/firmware-app.md, rule 2), also with the host vanishing
mid-path on top of the fault. From the instant the host wrote that frame, a link that held it adds
its delay (bounded here too)."""
from __future__ import annotations

import re

import pytest

from wmrfil.cli import main
from wmrfil.fil.fault_campaign import run_faulty_track
from wmrfil.fil.faults import BASE_PERIOD_S, Fault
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
TARGETS = ("native", "qemu")
NAMES = lambda f: f"{f.kind}-{f.rate:g}" + ("-echo" if f.echo else "") + ("-gaps" if f.between_frames else "")  # noqa: E731


@pytest.fixture(scope="module")
def clean() -> dict:
    return {target: run_faulty_track(Fault("none"), target) for target in TARGETS}


def held_s(fault: Fault) -> float:
    """How long the proxy holds a frame it hits (delay, reorder): what it adds from the host's write."""
    return {"delay": fault.delay_ticks, "reorder": 1}.get(fault.kind, 0) * BASE_PERIOD_S


def check(run, clean_run) -> None:
    assert run.stop_after_s <= STOP_BOUND_S + 1e-9, f"{run.fault}: wheels at rest {run.stop_after_s:.1f} s after"
    assert run.stop_after_write_s <= STOP_BOUND_S + held_s(run.fault) + 1e-9, run.fault
    if run.failure:
        assert run.steps < STEPS and "robot" in run.failure, run.failure
    else:
        assert run.steps == STEPS
        assert run.metrics.iae == pytest.approx(clean_run.metrics.iae, rel=IAE_BOUND), run.fault
        assert run.metrics.final_error_m == pytest.approx(clean_run.metrics.final_error_m, abs=0.02)
    print(f"[fault {run.fault.kind} {run.fault.rate:g}] {'failed: ' + run.failure if run.failure else 'completed'}; "
          f"at rest {run.stop_after_s:.1f} s after the last valid host frame ({run.stop_after_write_s:.1f} s after "
          f"the host wrote it); host frames {run.counts.host_frames}, intact {run.counts.forwarded_intact}, "
          f"noise bytes {run.counts.noise_bytes}")


def test_the_fault_free_run_completes(clean) -> None:
    for target, run in clean.items():
        assert not run.failure and run.steps == STEPS, (target, run.failure)
        assert run.stop_after_s <= STOP_BOUND_S


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("fault", FAULTS, ids=NAMES)
def test_fault(fault, target, clean) -> None:
    run = run_faulty_track(fault, target)
    check(run, clean[target])
    if fault.kind == "silence":
        assert "link timeout" in run.failure  # the host says why
    if fault.kind in ("echo", "drop", "duplicate", "reorder") or fault.between_frames:
        assert not run.failure, run.failure  # nothing is lost: the protocol absorbs these
    # and the host vanishing mid-path on top of the fault: the wheels stop within 0.5 s all the same
    # (delay 0.3 under QEMU measured 0.6 s until the link bridge: fil/link_bridge.py)
    gone = run_faulty_track(fault, target, host_leaves_at=40)
    assert gone.failure and gone.steps < STEPS, gone.failure
    assert gone.stop_after_s <= STOP_BOUND_S + 1e-9, f"{fault}: host gone, at rest {gone.stop_after_s:.1f} s after"
    assert gone.stop_after_write_s <= STOP_BOUND_S + held_s(fault) + 1e-9, fault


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
    # the one line besides the note that the emulated robot's link is unsigned (issue 15)
    err = "".join(line for line in capsys.readouterr().err.splitlines(True) if "the link is unsigned" not in line)
    assert err.count("\n") == 1 and run.failure in err
