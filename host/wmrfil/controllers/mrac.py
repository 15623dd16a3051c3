"""Model reference adaptive augmentation of the point-h kinematic law (paper eq. 18-40).

Reading of the paper (docs/controller.md gives the reasons):

* The state w is the world-frame position of the point h, w = (x_h, y_h). Seen through the
  input transform nu = J(psi) (u, w_body) (J the 2x2 point-h Jacobian, the top rows of the
  paper's B), the point h is an exact integrator h' = nu: the paper's A (the psi column of the
  linearised eq. 12) and the cos/sin in A_m, B_m vanish from the matrices; the heading row of
  eq. 23 is the zero dynamics of point-h control and is dropped. So A = 0, B = I (2x2).
* Reference model (eq. 18, 22): a virtual point h_m tracking the path h_ref with an LQR on that
  integrator, h_m' = r + A_m (h_m - h_ref), A_m = A - B K_lqr, K_lqr = lqr(A, B, Q, R); r = h_ref'
  is the reference velocity (the paper's u_r). h_m starts at the robot, so e(0) = 0 and the
  model is the transient the robot should follow (section III.A).
* u_a = beta1 z + beta2 r (eq. 25) with z = h - h_ref, added to the kinematic law's world-frame
  velocity of h; in body velocities (u, w) it adds J^{-1} u_a.
* Adaptation (eq. 32-33 with a rate Gamma): beta1' = -Gamma B^T P e z^T, beta2' = -Gamma B^T P e r^T,
  e = h - h_m, P from A_m^T P + P A_m = -Q_lyap (eq. 38, control.lyap). Robustness
  (switchable): sigma-modification (- sigma beta), projection onto the box |beta_ij| <= beta_max,
  or off (the paper's pure law).
* Saturation: the velocity the limiter removes (hedge = J(psi)(v_limited - v) in world frame) is
  added to the reference model too (pseudo-control hedging), so the model does not ask for what
  the actuators cannot give and the adaptation does not wind up on it.

The discrete update (Euler at the control period Ts), which firmware/core reproduces, is
`MracState.step`; every array is batched over robots (leading axis n). Its `exact_feedforward`
option carries the reference model as its offset o = h_m - h_ref from the path, so that the model's
feed-forward is the path's own displacement over the period rather than Ts r(t_k): the Euler step
takes the reference velocity at the tick, and on a curved path (centripetal acceleration a_c) that
leaves h_m a steady Ts a_c / (2 K_lqr) off the path (25 mm on the paper's circle), which the
adaptation then teaches the robot to follow (docs/model.md, "Tracking accuracy").
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from ..protocol.params import default_params

_MRAC_GAMMA = default_params()["mrac_gamma"]  # the firmware's one adaptation rate (protocol/wmr.toml)


class Modification(str, Enum):
    SIGMA = "sigma"
    PROJECTION = "projection"
    OFF = "off"


@dataclass(frozen=True)
class MracGains:
    """Design choices of the MRAC; docs/controller.md justifies the defaults.

    lqr_q, lqr_r: diagonal LQR weights of the reference model (K_lqr = sqrt(q / r) per axis here).
    lyap_q: diagonal Q of the Lyapunov equation (eq. 38).
    gamma_w, gamma_r: adaptation rates of beta1 (on z) and beta2 (on r).
    sigma: sigma-modification leakage [1/s]; beta_max: projection box.
    hedge: add the limiter's shortfall to the reference model.
    normalise: divide the adaptation rates by m^2 = 1 + |z|^2 + |r|^2 (regressor normalisation).
    """

    lqr_q: tuple[float, float] = (4.0, 4.0)  # K_lqr = 2 1/s (tools/tune_mrac.py)
    lqr_r: tuple[float, float] = (1.0, 1.0)
    lyap_q: tuple[float, float] = (1.0, 1.0)
    gamma_w: float = _MRAC_GAMMA
    gamma_r: float = _MRAC_GAMMA
    modification: Modification = Modification.SIGMA
    sigma: float = 0.02
    beta_max: float = 3.0
    hedge: bool = True
    normalise: bool = True

    def __post_init__(self) -> None:
        for name in ("lqr_q", "lqr_r", "lyap_q"):
            values = getattr(self, name)
            if len(values) != 2 or min(values) <= 0:
                raise ValueError(f"MRAC {name} needs two values > 0, got {values}")
        if self.gamma_w < 0 or self.gamma_r < 0 or self.sigma < 0 or not self.beta_max > 0:
            raise ValueError("MRAC rates and sigma must be >= 0 and beta_max > 0")
        object.__setattr__(self, "modification", Modification(self.modification))


@dataclass(frozen=True)
class MracDesign:
    """The constant matrices of the discrete update (what the C export writes out)."""

    k_lqr: np.ndarray  # (2, 2)
    a_m: np.ndarray  # (2, 2) = -k_lqr
    p: np.ndarray  # (2, 2) solves a_m^T P + P a_m = -Q_lyap
    gains: MracGains

    @staticmethod
    def from_gains(gains: MracGains | None = None) -> "MracDesign":
        import control  # python-control: slow to import, needed only here
        g = gains or MracGains()
        a, b = np.zeros((2, 2)), np.eye(2)
        k_lqr, _, _ = control.lqr(a, b, np.diag(g.lqr_q), np.diag(g.lqr_r))
        k_lqr = np.asarray(k_lqr, dtype=float)
        a_m = a - b @ k_lqr
        p = np.asarray(control.lyap(a_m.T, np.diag(g.lyap_q)), dtype=float)
        return MracDesign(k_lqr, a_m, p, g)

    def constants(self, ts: float) -> dict[str, object]:
        """Every constant of the discrete update, by name (for the firmware's generated header)."""
        g = self.gains
        return {"ts": ts, "a_m": self.a_m.tolist(), "p": self.p.tolist(), "k_lqr": self.k_lqr.tolist(),
                "gamma_w": g.gamma_w, "gamma_r": g.gamma_r, "sigma": g.sigma, "beta_max": g.beta_max,
                "modification": {"off": 0, "sigma": 1, "projection": 2}[g.modification.value],
                "normalise": int(g.normalise), "hedge": int(g.hedge)}

    def check_discrete_stability(self, ts: float) -> None:
        """The Euler reference model h_m[k+1] = (I + Ts A_m) ... must be stable at Ts."""
        rho = max(abs(np.linalg.eigvals(np.eye(2) + ts * self.a_m)))
        if rho >= 1:
            raise ValueError(f"reference model unstable at Ts = {ts} s (|eig(I + Ts A_m)| = {rho:.3f})")


@dataclass
class MracState:
    """Per-robot adaptive state: beta1, beta2 (n, 2, 2) and the reference model point h_m (n, 2)."""

    beta1: np.ndarray
    beta2: np.ndarray
    h_m: np.ndarray
    started: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    offset: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # h_m - h_ref (exact_feedforward)

    @staticmethod
    def zeros(n: int) -> "MracState":
        return MracState(np.zeros((n, 2, 2)), np.zeros((n, 2, 2)), np.zeros((n, 2)), np.zeros(n, dtype=bool),
                         np.zeros((n, 2)))

    def adaptive_term(self, z: np.ndarray, r: np.ndarray) -> np.ndarray:
        """u_a = beta1 z + beta2 r (eq. 25), world-frame velocity of h, (n, 2)."""
        return np.einsum("nij,nj->ni", self.beta1, z) + np.einsum("nij,nj->ni", self.beta2, r)

    def lyapunov(self, e: np.ndarray, design: MracDesign, beta1_ideal: np.ndarray,
                 beta2_ideal: np.ndarray) -> np.ndarray:
        """Eq. 35 with the rates: V = e^T P e / 2 + tr(b1~^T b1~) / (2 g_w) + tr(b2~^T b2~) / (2 g_r)."""
        g = design.gains
        d1, d2 = beta1_ideal - self.beta1, beta2_ideal - self.beta2
        v = 0.5 * np.einsum("ni,ij,nj->n", e, design.p, e)
        if g.gamma_w > 0:
            v = v + 0.5 * np.einsum("nij,nij->n", d1, d1) / g.gamma_w
        if g.gamma_r > 0:
            v = v + 0.5 * np.einsum("nij,nij->n", d2, d2) / g.gamma_r
        return v

    def step(self, h: np.ndarray, h_ref: np.ndarray, r: np.ndarray, hedge: np.ndarray, design: MracDesign,
             ts: float, a_m: np.ndarray | None = None, p: np.ndarray | None = None,
             dead_zone: float = 0.0, exact_feedforward: bool = False) -> np.ndarray:
        """Advance one control period; returns e = h - h_m used by the update (n, 2).

        Exact order (the C code does the same):
            if first step: h_m = h
            z = h - h_ref;  e = h - h_m;  g = P e                     (B = I so B^T P e = P e)
            if normalise: g = g / (1 + z.z + r.r)
            beta1 += Ts * (-gamma_w * g z^T - s * beta1)            (s = sigma if sigma-mod else 0)
            beta2 += Ts * (-gamma_r * g r^T - s * beta2)
            projection: clip every entry of beta1, beta2 to [-beta_max, beta_max]
            h_m += Ts * (r + A_m (h_m - h_ref) + hedge)               (hedge = 0 if hedging is off)
        The adaptive term of this period is computed before the update, with the old betas.
        Options of the improved controller (docs/controller.md), all off by default (the paper's
        update, the firmware's): a_m, p (n, 2, 2) per robot instead of the design's (a reference
        model that follows the law's own gains); dead_zone [m]: no gradient term while |e| is
        below it (the leakage still runs, so a right model lets beta decay to 0);
        exact_feedforward: the model is kept as its offset o = h_m - h_ref from the path, h_m = h_ref + o
        at every step (o = h - h_ref on the first), and advanced without r,
            o += Ts * (A_m o + hedge)
        i.e. h_m moves by the path's exact displacement h_ref[k+1] - h_ref[k] instead of Ts r[k].
        """
        g = design.gains
        if self.started.shape != (h.shape[0],):
            self.started = np.zeros(h.shape[0], dtype=bool)
        if self.offset.shape != h.shape:
            self.offset = np.zeros_like(h)
        if exact_feedforward:
            self.offset = np.where(self.started[:, None], self.offset, h - h_ref)
            self.h_m = h_ref + self.offset
        self.h_m = np.where(self.started[:, None], self.h_m, h)
        self.started = np.ones(h.shape[0], dtype=bool)
        z = h - h_ref
        e = h - self.h_m
        pe = e @ design.p.T if p is None else np.einsum("nij,nj->ni", p, e)
        if dead_zone > 0:
            pe = np.where((np.hypot(e[:, 0], e[:, 1]) < dead_zone)[:, None], 0.0, pe)
        if g.normalise:
            pe = pe / (1.0 + (z * z).sum(-1) + (r * r).sum(-1))[:, None]
        leak = g.sigma if g.modification is Modification.SIGMA else 0.0
        self.beta1 = self.beta1 + ts * (-g.gamma_w * pe[:, :, None] * z[:, None, :] - leak * self.beta1)
        self.beta2 = self.beta2 + ts * (-g.gamma_r * pe[:, :, None] * r[:, None, :] - leak * self.beta2)
        if g.modification is Modification.PROJECTION:
            self.beta1 = np.clip(self.beta1, -g.beta_max, g.beta_max)
            self.beta2 = np.clip(self.beta2, -g.beta_max, g.beta_max)
        offset = self.h_m - h_ref
        pull = offset @ design.a_m.T if a_m is None else np.einsum("nij,nj->ni", a_m, offset)
        if g.hedge:
            pull = pull + hedge
        if exact_feedforward:  # h_m is rebuilt on the next step's path point
            self.offset = offset + ts * pull
        else:
            self.h_m = self.h_m + ts * (r + pull)
        return e


def point_jacobian(psi: np.ndarray, a: float) -> np.ndarray:
    """J(psi) (n, 2, 2): world-frame velocity of h = J (u, w); the top rows of the paper's B."""
    c, s = np.cos(psi), np.sin(psi)
    return np.stack([np.stack([c, -a * s], axis=-1), np.stack([s, a * c], axis=-1)], axis=-2)
