"""ctypes mirrors of core/mrac.h and core/proposed_ctl.h, and a builder of the core library with a
chosen gain_mlp.h (the export's own compile step, so the tests run the C the export measures)."""

from __future__ import annotations

import ctypes
from ctypes import POINTER, Structure, c_bool, c_float, c_int, c_uint32
from pathlib import Path

from wmrfil.learn.export import compile_core_library

SOURCES = ("nn_gains.c", "mrac.c", "proposed_ctl.c", "kinematic.c", "limiter.c", "wmr_trig.c")
Mat2 = (c_float * 2) * 2


class Vec2(Structure):
    _fields_ = [("x", c_float), ("y", c_float)]


class BodyVel(Structure):
    _fields_ = [("u", c_float), ("w", c_float)]


class Limits(Structure):
    _fields_ = [("u_max", c_float), ("w_max", c_float), ("du_max", c_float), ("dw_max", c_float)]


class Limiter(Structure):
    _fields_ = [("previous", BodyVel)]


class MracParams(Structure):
    _fields_ = [("a_m", Mat2), ("p", Mat2), ("gamma_w", c_float), ("gamma_r", c_float),
                ("sigma", c_float), ("beta_max", c_float), ("mode", c_int), ("normalise", c_bool),
                ("hedge", c_bool)]


class MracState(Structure):
    _fields_ = [("beta1", Mat2), ("beta2", Mat2), ("h_m", Vec2), ("started", c_bool)]


class ProposedParams(Structure):
    _fields_ = [("a", c_float), ("lx", c_float), ("ly", c_float), ("kx_fixed", c_float),
                ("ky_fixed", c_float), ("nn_enable", c_bool), ("mrac_enable", c_bool),
                ("limits", Limits), ("mrac", MracParams)]


class ProposedInputs(Structure):
    _fields_ = [("x_h", c_float), ("y_h", c_float), ("psi", c_float), ("x_d", c_float),
                ("y_d", c_float), ("psi_d", c_float), ("xd_dot", c_float), ("yd_dot", c_float)]


class ProposedOutput(Structure):
    _fields_ = [("command", BodyVel), ("kx", c_float), ("ky", c_float), ("beta_norm", c_float),
                ("mrac_error", c_float), ("faults", c_uint32)]


class ProposedState(Structure):
    _fields_ = [("mrac", MracState), ("limiter", Limiter)]


MODES = {"off": 0, "sigma": 1, "projection": 2}


def load(out: Path, header_dir: Path | None = None, float_weights: bool = False) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(compile_core_library(out, header_dir, float_weights, SOURCES)))
    sigs = {
        "wmr_mrac_reset": (None, [POINTER(MracState)]),
        "wmr_mrac_default_params": (None, [POINTER(MracParams)]),
        "wmr_mrac_step": (Vec2, [POINTER(MracState), POINTER(MracParams), Vec2, Vec2, Vec2, Vec2, c_float]),
        "wmr_mrac_adaptive_term": (Vec2, [POINTER(MracState), Vec2, Vec2]),
        "wmr_proposed_ctl_default_params": (None, [POINTER(ProposedParams)]),
        "wmr_proposed_ctl_reset": (None, [POINTER(ProposedState)]),
        "wmr_proposed_ctl_step": (None, [POINTER(ProposedState), POINTER(ProposedParams),
                                         POINTER(ProposedInputs), c_float, POINTER(ProposedOutput)]),
        "wmr_proposed_ctl_command": (None, [POINTER(ProposedState), POINTER(ProposedParams),
                                            POINTER(ProposedInputs), POINTER(ProposedOutput)]),
        "wmr_proposed_ctl_update": (None, [POINTER(ProposedState), POINTER(ProposedParams),
                                           POINTER(ProposedInputs), BodyVel, c_float, POINTER(ProposedOutput)]),
        "wmr_limit_command": (BodyVel, [POINTER(Limiter), POINTER(Limits), BodyVel, c_float]),
        "wmr_nn_gains_weight_bits": (c_int, []),
    }
    for name, (restype, argtypes) in sigs.items():
        fn = getattr(lib, name)
        fn.restype = restype
        fn.argtypes = argtypes
    return lib


def mat2(m) -> Mat2:  # type: ignore[no-untyped-def]
    out = Mat2()
    for i in range(2):
        for j in range(2):
            out[i][j] = float(m[i][j])
    return out


def from_mat2(m: Mat2) -> list[list[float]]:
    return [[m[i][j] for j in range(2)] for i in range(2)]
