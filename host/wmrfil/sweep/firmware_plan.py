"""The TRACK_START plan of a sweep path for the firmware: the paper's paths by their built-in
kinds, CSV files and random paths streamed (the random path sampled at the control period)."""
from __future__ import annotations

import numpy as np

from ..protocol import PathKind, TrackStart
from ..fil.controller_build import wire_controller
from ..protocol.messages import Controller
# the knots of a random path (a track streams it resampled at the firmware's own period)
from ..protocol.messages import CONTROL_PERIOD_S as CONTROL_PERIOD
from ..track import TrackPlan, plan_track
from ..trajectories import CsvPath
from .runs import make_path
from .spec import SweepSpec


def firmware_plan(spec: SweepSpec, path: str, controller: str) -> TrackPlan:
    if not path.startswith("random-"):
        return plan_track(path, controller, spec.duration)
    traj = make_path(spec, path)
    duration = float(spec.duration or traj.default_duration)
    t = np.arange(int(round(duration / CONTROL_PERIOD)) + 1) * CONTROL_PERIOD
    ref = traj.sample(t)
    streamed = CsvPath(t, ref.x_ref, ref.y_ref, name=path)
    start = TrackStart(path=int(PathKind.STREAMED), controller=int(Controller[wire_controller(controller)]),
                       duration=duration,
                       t_offset=0.0)
    return TrackPlan(path, streamed, start, duration, stream=True)
