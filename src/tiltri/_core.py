"""Thin ctypes binding over the C core (``core/``).

The binding only mirrors the core's structs, fills them from a validated
:class:`~tiltri.scenario.Scenario`, allocates the output arrays and calls
``tt_sim_run``. All of the math is in C. At load time the mirrors are checked
against the sizes the library reports (``tt_abi_sizeof``).
"""

from __future__ import annotations

import ctypes as C
import functools
from importlib import resources
from pathlib import Path
from typing import Any, Callable

import numpy as np

from .scenario import Scenario

RBF_MAX_NODES = 16
CMD_MAX_STEPS = 64
PLANT_NX = 7

STATUS = {
    0: "ok",
    1: "null pointer",
    2: "invalid parameter",
    3: "invalid time step",
    4: "non-finite measurement or reference",
    5: "attitude at gimbal lock",
    6: "non-finite control output",
    7: "non-finite plant state",
    8: "external controller failed",
}
TT_OK, TT_ERR_PARAM, TT_ERR_SINGULAR, TT_ERR_OUTPUT_NONFINITE, TT_ERR_PLANT_NONFINITE, TT_ERR_CALLBACK = 0, 2, 5, 6, 7, 8
DIVERGED = frozenset({TT_ERR_SINGULAR, TT_ERR_OUTPUT_NONFINITE, TT_ERR_PLANT_NONFINITE})

_LIBS = {"float64": "libtiltri_core.so", "float32": "libtiltri_core_f32.so"}

_dp = C.POINTER(C.c_double)


def _arr(t, *shape):
    for n in reversed(shape):
        t = t * n
    return t


class Types:
    """ctypes mirrors of the core's structs for one precision of tt_real."""

    def __init__(self, real: type):
        R = real
        self.real = R

        class Outer(C.Structure):
            _fields_ = [("J", _arr(R, 3)), ("k0", _arr(R, 3)), ("k1", _arr(R, 3)), ("k2", _arr(R, 3)),
                        ("u_max", _arr(R, 3)), ("anti_windup", C.c_int)]

        class RastcParams(C.Structure):
            _fields_ = [("outer", Outer), ("ups1", R), ("ups2", R), ("kappa", R), ("eps1", R),
                        ("gamma_th1", R), ("th1_0", R), ("n_nodes", C.c_int), ("mu", _arr(R, RBF_MAX_NODES)),
                        ("sigma", R), ("Gamma_Theta", R), ("lambda_Theta", R),
                        ("Theta0", _arr(R, RBF_MAX_NODES, 3)), ("gamma0", R), ("r0", R), ("cuc", C.c_int)]

        class RastcState(C.Structure):
            _fields_ = [("e0", _arr(R, 3)), ("th1_hat", R), ("zint", _arr(R, 3)),
                        ("Theta_hat", _arr(R, RBF_MAX_NODES, 3)), ("r", R), ("u_last", _arr(R, 3))]

        class SmcParams(C.Structure):
            _fields_ = [("outer", Outer), ("eta", _arr(R, 3))]

        class SmcState(C.Structure):
            _fields_ = [("e0", _arr(R, 3)), ("u_last", _arr(R, 3))]

        class Meas(C.Structure):
            _fields_ = [("Z", _arr(R, 3)), ("Omega", _arr(R, 3))]

        class Ref(C.Structure):
            _fields_ = [("yd", _arr(R, 3)), ("yd_dot", _arr(R, 3)), ("yd_ddot", _arr(R, 3))]

        class Output(C.Structure):
            _fields_ = [("u", _arr(R, 3)), ("e1", _arr(R, 3)), ("e2", _arr(R, 3)), ("v", _arr(R, 3)),
                        ("th1_hat", R), ("th2_hat", R), ("r", R), ("theta_norm", R)]

        StepFn = C.CFUNCTYPE(C.c_int, C.c_void_p, C.c_void_p, C.POINTER(Meas), C.POINTER(Ref), R,
                             C.POINTER(Output))

        class Controller(C.Structure):
            _fields_ = [("step", StepFn), ("params", C.c_void_p), ("state", C.c_void_p),
                        ("weights", C.POINTER(R)), ("n_weights", C.c_int)]

        for name, cls in list(locals().items()):
            if isinstance(cls, type) and name[0].isupper():
                setattr(self, name, cls)


FAULT_MAX_EVENTS = 16


class PlantParams(C.Structure):
    _fields_ = [(n, _arr(C.c_double, 3)) for n in ("J", "K_u", "tau_f")] + [
                ("n_faults", C.c_int), ("fault_t", _arr(C.c_double, FAULT_MAX_EVENTS)),
                ("fault_K_u", _arr(C.c_double, FAULT_MAX_EVENTS, 3)),
                ("fault_tau_f", _arr(C.c_double, FAULT_MAX_EVENTS, 3))] + \
               [(n, _arr(C.c_double, 3)) for n in ("dist_amp", "dist_freq", "dist_phase", "dist_offset")] + \
               [(n, C.c_double) for n in ("lambda_coef", "lambda_freq", "lambda_zeta", "zeta_decay",
                                          "zeta_gain", "zeta_forcing_amp", "zeta_forcing_freq")]


class Command(C.Structure):
    _fields_ = [("n_steps", C.c_int), ("t_step", _arr(C.c_double, CMD_MAX_STEPS)),
                ("value", _arr(C.c_double, CMD_MAX_STEPS + 1, 3))]


class SimParams(C.Structure):
    _fields_ = [("plant_dt", C.c_double), ("substeps", C.c_int), ("n_samples", C.c_long), ("command", Command)]


LOG_FIELDS = ("t", "Z", "Omega", "zeta", "y_d", "u", "e1", "e2", "v", "th1_hat", "th2_hat", "r", "theta_norm",
              "weights")


class Log(C.Structure):
    _fields_ = [("stride", C.c_long)] + [(n, _dp) for n in LOG_FIELDS]


class Report(C.Structure):
    _fields_ = [("status", C.c_int), ("rows", C.c_long), ("t_stop", C.c_double),
                ("x_stop", _arr(C.c_double, PLANT_NX)), ("nonfinite", C.c_int)]


class Core:
    """One loaded core library (double or float controllers)."""

    def __init__(self, path: Path, real: type):
        self.path = path
        self.lib = C.CDLL(str(path))
        self.T = Types(real)
        T, lib = self.T, self.lib
        lib.tt_abi_sizeof.restype = C.c_ulong
        lib.tt_abi_sizeof.argtypes = [C.c_int]
        mirrors = [T.RastcParams, T.RastcState, T.SmcParams, T.SmcState, PlantParams, SimParams, Log, Report,
                   T.Output, T.Meas, T.Ref, T.Controller, real]
        for i, m in enumerate(mirrors):
            if C.sizeof(m) != lib.tt_abi_sizeof(i):
                raise ImportError(f"{path}: binding mirror {getattr(m, '__name__', m)} has size {C.sizeof(m)}, "
                                  f"the library says {lib.tt_abi_sizeof(i)}; rebuild tiltri")
        sig = {
            "tt_rastc_init": (C.c_int, [C.POINTER(T.RastcParams), C.POINTER(T.RastcState)]),
            "tt_smc_init": (C.c_int, [C.POINTER(T.SmcParams), C.POINTER(T.SmcState)]),
            "tt_rastc_step": (C.c_int, [C.POINTER(T.RastcParams), C.POINTER(T.RastcState), C.POINTER(T.Meas),
                                        C.POINTER(T.Ref), real, C.POINTER(T.Output)]),
            "tt_smc_step": (C.c_int, [C.POINTER(T.SmcParams), C.POINTER(T.SmcState), C.POINTER(T.Meas),
                                      C.POINTER(T.Ref), real, C.POINTER(T.Output)]),
            "tt_rbf_phi": (None, [C.POINTER(T.RastcParams), C.POINTER(real), C.POINTER(real)]),
            "tt_controller_rastc": (None, [C.POINTER(T.Controller), C.POINTER(T.RastcParams), C.POINTER(T.RastcState)]),
            "tt_controller_smc": (None, [C.POINTER(T.Controller), C.POINTER(T.SmcParams), C.POINTER(T.SmcState)]),
            "tt_sim_run": (C.c_int, [C.POINTER(SimParams), C.POINTER(PlantParams), C.POINTER(C.c_double),
                                     C.POINTER(T.Controller), C.POINTER(Log), C.POINTER(Report)]),
            "tt_plant_deriv": (None, [C.POINTER(PlantParams), C.c_double, C.c_void_p, C.POINTER(C.c_double),
                                      C.POINTER(C.c_double), C.POINTER(C.c_double)]),
            "tt_plant_exogenous": (None, [C.POINTER(PlantParams), C.c_double, C.c_void_p]),
        }
        for name, (res, args) in sig.items():
            fn = getattr(lib, name)
            fn.restype, fn.argtypes = res, args

    # ---- filling structs from a scenario -------------------------------------------------
    def outer(self, s: Scenario):
        c = s.control
        return self.T.Outer(tuple(s.model_inertia), c.integral_gain_1_s2, c.attitude_gain_1_s, c.rate_gain_1_s,
                            c.torque_limit_n_m or (0.0, 0.0, 0.0), int(c.anti_windup))

    def rastc_params(self, s: Scenario, cuc: bool):
        c = s.control
        st, rbf, ds = c.super_twisting, c.rbf, c.dynamic_signal
        p = self.T.RastcParams()
        p.outer = self.outer(s)
        p.ups1, p.ups2, p.kappa, p.eps1 = st.upsilon1, st.upsilon2, st.kappa, st.epsilon1
        p.gamma_th1, p.th1_0 = st.gain_leakage_1_s, st.initial_gain
        p.n_nodes = len(rbf.centers)
        for j, mu in enumerate(rbf.centers):
            p.mu[j] = mu
            for i in range(3):
                p.Theta0[j][i] = rbf.initial_weight
        p.sigma, p.Gamma_Theta, p.lambda_Theta = rbf.width, rbf.learning_rate, rbf.weight_leakage
        p.gamma0, p.r0 = ds.decay_1_s, ds.initial
        p.cuc = int(cuc)
        return p

    def smc_params(self, s: Scenario):
        return self.T.SmcParams(self.outer(s), s.control.smc.switching_gain_rad_s2)


def plant_params(s: Scenario) -> PlantParams:
    """The plant struct of a scenario (SI)."""
    f, d, lam, z = s.actuator_fault, s.disturbance, s.uncertainty, s.unmodeled_dynamics
    pp = PlantParams()
    pp.J, pp.K_u, pp.tau_f = s.vehicle.inertia_kg_m2, f.effectiveness, f.bias_torque_n_m
    schedule = s.fault_schedule
    pp.n_faults = len(schedule)
    for k, (t, K_u, tau_f) in enumerate(schedule):
        pp.fault_t[k] = t
        pp.fault_K_u[k][:] = K_u
        pp.fault_tau_f[k][:] = tau_f
    pp.dist_amp, pp.dist_freq, pp.dist_phase, pp.dist_offset = (
        d.amplitude_n_m, d.frequency_rad_s, tuple(np.deg2rad(d.phase_deg)), d.offset_n_m)
    pp.lambda_coef, pp.lambda_freq, pp.lambda_zeta = lam.coefficient, lam.frequency_rad_s, lam.zeta_coupling
    pp.zeta_decay, pp.zeta_gain = z.decay_1_s, z.state_gain
    pp.zeta_forcing_amp, pp.zeta_forcing_freq = z.forcing_amplitude, z.forcing_frequency_rad_s
    return pp


def sim_params(s: Scenario) -> SimParams:
    sp = SimParams()
    sp.plant_dt = s.simulation.plant_step_s
    sp.substeps = s.simulation.substeps
    sp.n_samples = s.simulation.n_samples
    sp.command.n_steps = len(s.command.step_times_s)
    for i, t in enumerate(s.command.step_times_s):
        sp.command.t_step[i] = t
    for i, row in enumerate(s.command_values):
        sp.command.value[i][:] = tuple(row)
    return sp


@functools.cache
def load(precision: str = "float64") -> Core:
    """The core library for 'float64' or 'float32' controllers (cached)."""
    if precision not in _LIBS:
        raise ValueError(f"precision must be one of {sorted(_LIBS)}, not {precision!r}")
    path = Path(str(resources.files("tiltri") / "_lib" / _LIBS[precision]))
    return Core(path, C.c_double if precision == "float64" else C.c_float)


_VECTORS = ("Z", "Omega", "y_d", "u", "e1", "e2", "v")
_SCALARS = ("t", "zeta", "th1_hat", "th2_hat", "r", "theta_norm")


def run(s: Scenario, make_controller: Callable[[Core], tuple[Any, int]], precision: str = "float64",
        record_weights: bool = False, fields: tuple[str, ...] | None = None):
    """Run the closed loop. make_controller(core) returns (tt_controller struct, n_weights); the
    struct keeps whatever it points to alive (its ``_keep`` attribute).

    Returns (arrays: dict[str, ndarray], report: Report); arrays are cut to the rows written.
    With record_weights, ``arrays["weights"]`` holds the logged NN weights, (rows, n_weights).
    ``fields`` limits the log to those signals (the core skips the others).
    """
    core = load(precision)
    ctrl, n_weights = make_controller(core)
    rows = s.simulation.n_samples + 1
    keep = set(_VECTORS + _SCALARS) if fields is None else set(fields)
    widths = {n: 3 for n in _VECTORS if n in keep}  # columns per signal; scalars have 1
    widths.update({n: 1 for n in _SCALARS if n in keep})
    if record_weights and n_weights:
        widths["weights"] = n_weights
    # One row-major table of every signal: the core writes a single memory stream, and the
    # block is large enough to be backed by huge pages. Each signal is a strided view into it.
    block = np.empty((rows, sum(widths.values())))
    base, out, log, col = block.ctypes.data, {}, Log(stride=block.shape[1]), 0
    for n, w in widths.items():
        out[n] = block[:, col] if n in _SCALARS else block[:, col:col + w]
        setattr(log, n, C.cast(base + 8 * col, _dp))
        col += w
    rep = Report()
    x0 = np.ascontiguousarray(s.initial_state, dtype=float)
    core.lib.tt_sim_run(C.byref(sim_params(s)), C.byref(plant_params(s)), x0.ctypes.data_as(_dp),
                        C.byref(ctrl), C.byref(log), C.byref(rep))
    return {n: a[: rep.rows] for n, a in out.items()}, rep
