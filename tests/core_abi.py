"""The one Python description of firmware/core's C ABI (ctypes structs and function signatures),
used by tests/firmware and tests/export. Every struct names its C type (`C_TYPE`);
tests/firmware/test_abi.py compiles a C program over the core headers and checks each struct's
sizeof and every field's offsetof against these mirrors, so a header change that is not made here
fails there, not as garbage numbers."""
from __future__ import annotations

import ctypes
from ctypes import POINTER, Structure, c_bool, c_float, c_int, c_int32, c_uint32

Mat2 = (c_float * 2) * 2


class BodyVel(Structure):
    C_TYPE = "wmr_body_vel_t"
    _fields_ = [("u", c_float), ("w", c_float)]


class WheelSpeeds(Structure):
    C_TYPE = "wmr_wheel_speeds_t"
    _fields_ = [("left", c_float), ("right", c_float)]


class Geometry(Structure):
    C_TYPE = "wmr_geometry_t"
    _fields_ = [("wheel_radius", c_float), ("track", c_float)]


class KinGains(Structure):
    C_TYPE = "wmr_kin_gains_t"
    _fields_ = [("kx", c_float), ("ky", c_float), ("lx", c_float), ("ly", c_float)]


class Limits(Structure):
    C_TYPE = "wmr_limits_t"
    _fields_ = [("u_max", c_float), ("w_max", c_float), ("du_max", c_float), ("dw_max", c_float)]


class Limiter(Structure):
    C_TYPE = "wmr_limiter_t"
    _fields_ = [("previous", BodyVel)]


class PdGains(Structure):
    C_TYPE = "wmr_pd_gains_t"
    _fields_ = [("kff", c_float), ("kp", c_float), ("kd", c_float), ("dt_pd", c_float)]


class PdState(Structure):
    C_TYPE = "wmr_pd_state_t"
    _fields_ = [("e_prev", c_float), ("primed", c_bool)]


class Odometry(Structure):
    C_TYPE = "wmr_odometry_t"
    _fields_ = [("x_c", c_float), ("y_c", c_float), ("psi", c_float), ("counts_left", c_uint32),
                ("counts_right", c_uint32)]


class EncoderConfig(Structure):
    C_TYPE = "wmr_encoder_config_t"
    _fields_ = [("geometry", Geometry), ("counts_per_rev", c_float)]


class Path(Structure):
    C_TYPE = "wmr_path_t"
    _fields_ = [("kind", c_int), ("line_slope", c_float)]


class PathPoint(Structure):
    C_TYPE = "wmr_path_point_t"
    _fields_ = [("x", c_float), ("y", c_float), ("x_dot", c_float), ("y_dot", c_float),
                ("x_ddot", c_float), ("y_ddot", c_float), ("psi", c_float)]


class Vec2(Structure):
    C_TYPE = "wmr_vec2_t"
    _fields_ = [("x", c_float), ("y", c_float)]


class MracParams(Structure):
    C_TYPE = "wmr_mrac_params_t"
    _fields_ = [("a_m", Mat2), ("p", Mat2), ("gamma_w", c_float), ("gamma_r", c_float),
                ("sigma", c_float), ("beta_max", c_float), ("mode", c_int), ("normalise", c_bool),
                ("hedge", c_bool), ("exact_feedforward", c_bool), ("dead_zone_m", c_float)]


class MracState(Structure):
    C_TYPE = "wmr_mrac_state_t"
    _fields_ = [("beta1", Mat2), ("beta2", Mat2), ("h_m", Vec2), ("started", c_bool), ("offset", Vec2)]


class ProposedParams(Structure):
    C_TYPE = "wmr_proposed_ctl_params_t"
    _fields_ = [("a", c_float), ("lx", c_float), ("ly", c_float), ("kx_fixed", c_float),
                ("ky_fixed", c_float), ("nn_enable", c_bool), ("mrac_enable", c_bool),
                ("limits", Limits), ("mrac", MracParams), ("law_hedge", c_bool)]


class ProposedInputs(Structure):
    C_TYPE = "wmr_proposed_ctl_inputs_t"
    _fields_ = [("x_h", c_float), ("y_h", c_float), ("psi", c_float), ("x_ref", c_float),
                ("y_ref", c_float), ("psi_ref", c_float), ("x_ref_dot", c_float), ("y_ref_dot", c_float)]


class ProposedFaults(Structure):
    C_TYPE = "wmr_proposed_ctl_faults_t"
    _fields_ = [("nn_invalid", c_bool), ("nonfinite", c_bool), ("bad_params", c_bool), ("adapt_bound", c_bool)]


class ProposedOutput(Structure):
    C_TYPE = "wmr_proposed_ctl_output_t"
    _fields_ = [("command", BodyVel), ("kx", c_float), ("ky", c_float), ("beta_norm", c_float),
                ("mrac_error", c_float), ("faults", ProposedFaults), ("law_correction", Vec2)]


class ProposedState(Structure):
    C_TYPE = "wmr_proposed_ctl_state_t"
    _fields_ = [("mrac", MracState), ("limiter", Limiter)]


STRUCTS: tuple[type[Structure], ...] = (
    BodyVel, WheelSpeeds, Geometry, KinGains, Limits, Limiter, PdGains, PdState, Odometry, EncoderConfig,
    Path, PathPoint, Vec2, MracParams, MracState, ProposedParams, ProposedInputs, ProposedFaults,
    ProposedOutput, ProposedState)
HEADERS = ("wmr_types.h", "kinematic.h", "limiter.h", "wheels.h", "odometry.h", "paths.h", "mrac.h",
           "proposed_ctl.h")

PATH_KINDS = {"circle": 0, "lemniscate": 1, "line": 2, "step": 3}
MRAC_MODES = {"off": 0, "sigma": 1, "projection": 2}

SIGNATURES = {
    "wmr_kinematic_law": (BodyVel, [c_float] * 5 + [POINTER(KinGains), c_float]),
    "wmr_wheels_from_body": (WheelSpeeds, [BodyVel, POINTER(Geometry)]),
    "wmr_body_from_wheels": (BodyVel, [WheelSpeeds, POINTER(Geometry)]),
    "wmr_pd_step": (c_float, [POINTER(PdState), POINTER(PdGains), c_float, c_float]),
    "wmr_count_delta": (c_int32, [c_uint32, c_uint32]),
    "wmr_odometry_update": (BodyVel, [POINTER(Odometry), POINTER(EncoderConfig), c_uint32, c_uint32, c_float]),
    "wmr_path_eval": (PathPoint, [POINTER(Path), c_float]),
    "wmr_limit_command": (BodyVel, [POINTER(Limiter), POINTER(Limits), BodyVel, c_float]),
    "wmr_mrac_reset": (None, [POINTER(MracState)]),
    "wmr_mrac_default_params": (None, [POINTER(MracParams)]),
    "wmr_mrac_step": (Vec2, [POINTER(MracState), POINTER(MracParams), Vec2, Vec2, Vec2, Vec2, c_float]),
    "wmr_mrac_adaptive_term": (Vec2, [POINTER(MracState), Vec2, Vec2]),
    "wmr_proposed_ctl_default_params": (None, [POINTER(ProposedParams)]),
    "wmr_proposed_ctl_reset": (None, [POINTER(ProposedState)]),
    "wmr_proposed_ctl_step": (None, [POINTER(ProposedState), POINTER(ProposedParams), POINTER(ProposedInputs),
                                     c_float, POINTER(ProposedOutput)]),
    "wmr_proposed_ctl_command": (None, [POINTER(ProposedState), POINTER(ProposedParams), POINTER(ProposedInputs),
                                        POINTER(ProposedOutput)]),
    "wmr_proposed_ctl_update": (None, [POINTER(ProposedState), POINTER(ProposedParams), POINTER(ProposedInputs),
                                       BodyVel, c_float, POINTER(ProposedOutput)]),
    "wmr_nn_gains_weight_bits": (c_int, []),
}


def bind(lib: ctypes.CDLL) -> ctypes.CDLL:
    """Declare the signature of every described function the library has (a library built from
    part of core/ has only theirs); returns lib."""
    for name, (restype, argtypes) in SIGNATURES.items():
        try:
            fn = getattr(lib, name)
        except AttributeError:
            continue
        fn.restype = restype
        fn.argtypes = argtypes
    return lib


def layout_program() -> str:
    """C source printing `TYPE sizeof` and `TYPE.field offsetof` for every described struct."""
    lines = [*(f'#include "{h}"' for h in HEADERS), "#include <stddef.h>", "#include <stdio.h>", "",
             "int main(void)", "{"]
    for s in STRUCTS:
        lines.append(f'    (void)printf("{s.C_TYPE} %zu\\n", sizeof({s.C_TYPE}));')
        for name, *_ in s._fields_:
            lines.append(f'    (void)printf("{s.C_TYPE}.{name} %zu\\n", offsetof({s.C_TYPE}, {name}));')
    lines += ["    return 0;", "}", ""]
    return "\n".join(lines)


def python_layout() -> dict[str, int]:
    """What layout_program should print, from the ctypes mirrors."""
    out: dict[str, int] = {}
    for s in STRUCTS:
        out[s.C_TYPE] = ctypes.sizeof(s)
        for name, *_ in s._fields_:
            out[f"{s.C_TYPE}.{name}"] = getattr(s, name).offset
    return out
