"""ctypes mirrors of the firmware/core structs and function signatures (libwmrcore.so)."""

from __future__ import annotations

import ctypes
from ctypes import POINTER, Structure, c_bool, c_float, c_int, c_int32, c_uint32


class BodyVel(Structure):
    _fields_ = [("u", c_float), ("w", c_float)]


class WheelSpeeds(Structure):
    _fields_ = [("left", c_float), ("right", c_float)]


class Geometry(Structure):
    _fields_ = [("wheel_radius", c_float), ("track", c_float)]


class KinGains(Structure):
    _fields_ = [("kx", c_float), ("ky", c_float), ("lx", c_float), ("ly", c_float)]


class Limits(Structure):
    _fields_ = [("u_max", c_float), ("w_max", c_float), ("du_max", c_float), ("dw_max", c_float)]


class Limiter(Structure):
    _fields_ = [("previous", BodyVel)]


class PdGains(Structure):
    _fields_ = [("kff", c_float), ("kp", c_float), ("kd", c_float), ("dt_pd", c_float)]


class PdState(Structure):
    _fields_ = [("e_prev", c_float), ("primed", c_bool)]


class Odometry(Structure):
    _fields_ = [
        ("x", c_float), ("y", c_float), ("psi", c_float),
        ("counts_left", c_uint32), ("counts_right", c_uint32),
    ]


class EncoderConfig(Structure):
    _fields_ = [("geometry", Geometry), ("counts_per_rev", c_float)]


class Path(Structure):
    _fields_ = [("kind", c_int), ("line_slope", c_float)]


class PathPoint(Structure):
    _fields_ = [
        ("x", c_float), ("y", c_float), ("x_dot", c_float), ("y_dot", c_float),
        ("x_ddot", c_float), ("y_ddot", c_float), ("psi", c_float),
    ]


PATH_KINDS = {"circle": 0, "lemniscate": 1, "line": 2, "step": 3}


def bind(lib: ctypes.CDLL) -> ctypes.CDLL:
    """Declare the signatures used by the tests; returns lib."""
    sigs = {
        "wmr_kinematic_law": (BodyVel, [c_float] * 5 + [POINTER(KinGains), c_float]),
        "wmr_wheels_from_body": (WheelSpeeds, [BodyVel, POINTER(Geometry)]),
        "wmr_body_from_wheels": (BodyVel, [WheelSpeeds, POINTER(Geometry)]),
        "wmr_pd_step": (c_float, [POINTER(PdState), POINTER(PdGains), c_float, c_float]),
        "wmr_count_delta": (c_int32, [c_uint32, c_uint32]),
        "wmr_odometry_update": (
            BodyVel, [POINTER(Odometry), POINTER(EncoderConfig), c_uint32, c_uint32, c_float]
        ),
        "wmr_path_eval": (PathPoint, [POINTER(Path), c_float]),
        "wmr_limit_command": (BodyVel, [POINTER(Limiter), POINTER(Limits), BodyVel, c_float]),
    }
    for name, (restype, argtypes) in sigs.items():
        fn = getattr(lib, name)
        fn.restype = restype
        fn.argtypes = argtypes
    return lib
