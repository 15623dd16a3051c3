"""The simulator's model of the emulated robot: `host-tool sim --plant emulated`.

The emulator's motor-level plant (fil/motor_plant.py, the very class `host-tool track` runs) with
what the firmware does around it, in the firmware's order (docs/firmware-app.md): per base tick,
encoder odometry, then (every control period) the control step, then the sampled per-wheel
loop (wheels.pd_step) whose duties are held for the tick. The controller sees what the firmware
sees: the odometry's point h and heading (x_h, y_h, psi), not the true state. The loop is vectorised over the
batch with the same numpy references the C firmware is held to (wmrfil.wheels); each robot's
physics is one MotorLevelPlant (or, for an identified eq.-12 robot, one Eq12Plant).
"""
from __future__ import annotations

import numpy as np

from .disturbances import Disturbance
from .fil.eq12_plant import make_plant
from .fil.motor_plant import MotorPlantState
from .model import PSI, STATE_SIZE, U, W, X_H, Y_H
from .robots import Robot
from .wheels import EncoderConfig, OdometryState, PDGains, PDState, WheelGeometry, odometry_step, pd_step, wheel_speeds


class EmulatedPlant:
    """n emulated robots (motor-level physics + the firmware's odometry and wheel loop)."""

    def __init__(self, robot: Robot, disturbance: Disturbance, n: int, control_period: float) -> None:
        loop = robot.wheel_loop
        if loop is None or not robot.emulatable:
            robot.motor_robot()  # raises the robot file error that says why
        if loop is None:
            raise RuntimeError("invariant broken: loop is None")
        self.robot = robot
        self.ticks = int(round(control_period * loop.rate_hz))
        if self.ticks < 1 or abs(self.ticks / loop.rate_hz - control_period) > 1e-9:
            raise ValueError(f"the wheel loop rate {loop.rate_hz:g} Hz must be a multiple of the control rate")
        self.base_period = 1.0 / loop.rate_hz
        a = robot.a
        params = robot.motor_robot()
        # h at the origin, heading +x: the firmware resets its odometry to the same pose at TRACK_START
        self.plants = [make_plant(params, disturbance, MotorPlantState(x_c=-a)) for _ in range(n)]
        self.geometry = WheelGeometry(robot.wheel_radius, robot.track)
        self.encoder = EncoderConfig(self.geometry, float(robot.counts_per_rev))
        self.gains = PDGains(loop.kff, loop.kp, loop.kd, self.base_period)
        left, right = self._counts()
        self.odometry = OdometryState.start(np.full(n, -a), np.zeros(n), np.zeros(n), left, right)
        self.measured_wheels = (np.zeros(n), np.zeros(n))
        self.pd = PDState.reset((2, n))
        self._fresh = True  # the first observation: odometry primed, nothing measured yet

    def _counts(self) -> tuple[np.ndarray, np.ndarray]:
        counts = np.array([p.encoder_counts() for p in self.plants], dtype=np.int64)
        return counts[:, 0], counts[:, 1]

    def _odometry_tick(self) -> None:
        left, right = self._counts()
        self.odometry, u_m, w_m = odometry_step(self.odometry, self.encoder, left, right, self.base_period)
        self.measured_wheels = wheel_speeds(u_m, w_m, self.geometry)

    def true_state(self) -> np.ndarray:
        out = np.empty((len(self.plants), STATE_SIZE))
        for i, p in enumerate(self.plants):
            st = p.state
            out[i, X_H], out[i, Y_H] = p.point_h()
            out[i, PSI], out[i, U], out[i, W] = st.psi, st.u, st.w
        return out

    def sensed(self, state: np.ndarray) -> np.ndarray:
        """(n, 3) odometry (x_h, y_h, psi) at this control instant (the base tick's odometry step)."""
        if not self._fresh:
            self._odometry_tick()
        self._fresh = False
        x_h, y_h = self.odometry.point_h(self.robot.a)
        return np.stack([x_h, y_h, self.odometry.psi], axis=-1)

    def advance(self, state: np.ndarray, command: np.ndarray, t0: float, period: float) -> np.ndarray:
        targets = np.stack(wheel_speeds(command[:, 0], command[:, 1], self.geometry))
        for j in range(self.ticks):
            if j:
                self._odometry_tick()
            duty, self.pd = pd_step(self.pd, self.gains, targets, np.stack(self.measured_wheels))
            for i, p in enumerate(self.plants):
                p.advance(float(duty[0, i]), float(duty[1, i]), self.base_period)
        return self.true_state()
