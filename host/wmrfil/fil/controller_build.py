"""Which firmware a host controller name runs, on a robot file (issue 18).

The firmware has two controllers on the wire (Controller.PROPOSED, Controller.KINEMATIC); the
host has three names, as `host-tool sim` has them:

* `proposed-paper`: the paper's configuration, the firmware as committed (generated/gain_mlp.h:
  the committed table2 network; generated/proposed_options.h: no law hedge, no dead zone) with
  lx = ly = 0.1 m/s;
* `proposed`: the improved controller (ProposedOptions()): the firmware built with
  GAIN_HEADER_DIR = a folder holding the robot's own network (models/ROBOT/gain_mlp.onnx, exported
  as `host-tool export` does), its robot_params.h and proposed_options.h with the law hedge, the
  dead zone and the exact feed-forward; lx = ly from the robot's limits, set over the link
  (protocol lx, ly); the robot's MRAC tuning (models/ROBOT/mrac.json, controllers.improved_tuning:
  K_lqr compiled in through the folder's mrac_constants.h, gamma over the link as mrac_gamma, the
  dead zone in proposed_options.h);
* `kinematic`: the committed firmware's fixed-gain law, with the robot's own baseline tuning set
  over the link (kx, ky from models/ROBOT/baselines.json, lx = ly = 0.1: controllers.baseline_tuning,
  what the simulator's and the sweep's kinematic baseline use), not the protocol's defaults.

The folder lives under firmware/build/controllers/ROBOT/ (build output, not committed); a header
is rewritten only when its text changes, so make rebuilds only then.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from ..controllers.mrac import MracGains
from ..control_law import SATURATION
from ..controllers.proposed import ProposedOptions, robot_model_path, saturation_from_limits
from ..errors import InputError
from ..resources import firmware_dir, model_path
from ..robots import Robot

FIRMWARE_CONTROLLERS = ("proposed", "proposed-paper", "kinematic")


def wire_controller(controller: str) -> str:
    """The firmware's Controller (protocol) name a host controller name runs as."""
    return "KINEMATIC" if controller == "kinematic" else "PROPOSED"


@dataclass(frozen=True)
class FirmwareBuild:
    controller: str  # the host's name
    wire: str  # the firmware's Controller (protocol) name
    header_dir: Path | None = None  # GAIN_HEADER_DIR of the build; None: firmware/generated/ as committed
    params: dict[str, float] = field(default_factory=dict)  # set over the link before the track
    model: Path | None = None  # the network the build carries
    options: ProposedOptions | None = None  # the options compiled in (None: the paper's)
    mrac: MracGains | None = None  # the MRAC design compiled in (None: the committed, MracGains())

    def twin_controller(self):  # type: ignore[no-untyped-def]
        """(network, options) the firmware's Python twin runs for this build (None, None: the committed)."""
        if self.header_dir is None:
            return None, None
        from ..learn.export import GAIN_HEADER, firmware_gain_model
        return firmware_gain_model(self.header_dir / GAIN_HEADER, self.model), self.options


def _write_if_changed(path: Path, text: str) -> bool:
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)
        return True
    return False


def firmware_build(controller: str, robot: Robot) -> FirmwareBuild:
    """The firmware and the link parameters of `controller` on `robot`; writes the improved
    controller's headers (seconds: the export quantises the network)."""
    if controller == "kinematic":
        from ..controllers import baseline_tuning
        gains = baseline_tuning(robot.name)[0]
        return FirmwareBuild(controller, wire_controller(controller),
                             params={"kx": gains.kx, "ky": gains.ky, "lx": gains.lx, "ly": gains.ly})
    if controller == "proposed-paper":
        return FirmwareBuild(controller, "PROPOSED", params={"lx": SATURATION, "ly": SATURATION}, model=model_path())
    if controller != "proposed":
        raise InputError(f"unknown controller '{controller}' (the firmware runs: {', '.join(FIRMWARE_CONTROLLERS)})")
    import shutil
    from ..controllers import improved_tuning
    from ..controllers.mrac import MracDesign
    from ..learn.export import GAIN_HEADER, MRAC_HEADER, OPTIONS_HEADER, mrac_header, proposed_options_header, \
        render_gain_header
    from ..protocol.messages import CONTROL_PERIOD_S
    from ..robots.header import HEADER_NAME, render_robot_header
    mrac, dead_zone = improved_tuning(robot.name)
    options = ProposedOptions(dead_zone_m=dead_zone)
    model = robot_model_path(robot.name)
    out = firmware_dir() / "build" / "controllers" / robot.name
    out.mkdir(parents=True, exist_ok=True)
    _write_if_changed(out / GAIN_HEADER, render_gain_header(model, 8, per_channel=True)[0])
    _write_if_changed(out / OPTIONS_HEADER, proposed_options_header(
        options.law_hedge, options.dead_zone_m, options.exact_feedforward,
        f"host-tool (fil/controller_build.py, robot '{robot.name}')"))
    _write_if_changed(out / HEADER_NAME, render_robot_header(robot))
    design = MracDesign.from_gains(mrac)
    design.check_discrete_stability(CONTROL_PERIOD_S)
    if _write_if_changed(out / MRAC_HEADER, mrac_header({**design.constants(CONTROL_PERIOD_S),
                                                          "exact_feedforward": options.exact_feedforward})):
        # a header that newly shadows generated/'s is not in the old objects' dependency lists
        shutil.rmtree(out / "build", ignore_errors=True)
    lx = saturation_from_limits(robot.a, robot.limits, options.saturation_scale)
    params = {"lx": lx, "ly": lx, "mrac_gamma": mrac.gamma_w}
    return FirmwareBuild(controller, "PROPOSED", out, params, model, options, mrac)
