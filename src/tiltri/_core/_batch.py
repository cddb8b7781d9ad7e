"""The batch engine of the core (tt_batch.h): many torque-level scenarios under one law in one call,
each run's outcome, trapezoid indices and response windows accumulated in C (no time series)."""

from __future__ import annotations

import ctypes as C
import math
from typing import Any, Callable

from ._binding import load, plant_params, sim_params
from ._registry import Report, Status

#: the laws whose steps the engine runs across lanes in vector passes: (tt_batch_law, cuc)
BATCH_LAWS = {"rastc": (1, 1), "rastc_nocuc": (1, 0), "smc": (0, 0)}
TT_BATCH_CONTROLLER = 2  #: any other law: each world's own tt_controller, stepped lane by lane
_STEP, _RECOVERY = 0, 1  #: tt_batch_window_kind


def _declare(lib: C.CDLL, world: type, result: type) -> None:
    if getattr(lib, "_batch_declared", False):
        return
    lib.tt_batch_work_size.restype, lib.tt_batch_work_size.argtypes = C.c_ulong, []
    lib.tt_batch_run.restype = C.c_int
    lib.tt_batch_run.argtypes = [C.c_int, C.c_long, C.POINTER(world), C.POINTER(result), C.c_void_p, C.c_ulong]
    lib._batch_declared = True


def _windows(core: Any, windows: list[Any], band: float, band_deg: float, envelope_s: float):
    """tt_batch_window array of tiltri.metrics.ResponseWindow list (their bands as the numpy path
    forms them: band |b - a| [rad] for a step, band_deg for a recovery)."""
    arr = (core.T.by_c_name["tt_batch_window"] * max(len(windows), 1))()
    for v, w in zip(arr, windows):
        v.t0, v.t1 = w.t0, w.t1
        if w.kind == "step":
            d = w.b - w.a
            v.kind, v.axis, v.target, v.sign, v.band = _STEP, w.axis, w.b, math.copysign(1.0, d), band * abs(d)
        else:
            v.kind, v.axis, v.t_pre, v.band = _RECOVERY, 0, w.t0 - envelope_s, band_deg
    return arr


#: worlds set up at once: run_batch runs a longer list slice by slice, so that its C structs (4-8 KiB
#: a world, world_bytes) stay under 32 MiB whatever the number of worlds
SLICE = 4096


def world_bytes(scenario: Any, controller: str, precision: str = "float64") -> int:
    """Bytes of the C structs run_batch sets up for one world of ``scenario``: the world, its
    result, loop settings, plant, law params and state, sensing params and state, windows."""
    core = load(precision)
    T, lib = core.T.by_c_name, core.lib
    info = core.laws[controller]
    n = sum(C.sizeof(T[k]) for k in ("tt_batch_world", "tt_batch_result", "tt_sim_params", "tt_plant_params",
                                      "tt_controller"))
    n += C.sizeof(T[info.params_type.decode()]) + info.state_size
    if scenario.sensors is not None or scenario.estimator is not None:
        n += C.sizeof(T["tt_sensing_params"]) + lib.tt_abi_sizeof(b"tt_sensing_state")
    return n


def run_batch(scenarios: list[Any], controller: str, precision: str = "float64",
              windows: Callable[[Any], tuple[list[Any], float, float, float]] | None = None,
              make: Callable[[Any, Any], Any] | None = None) -> list[Any]:
    """Run every scenario (the paper's torque-level plant, all on one time grid, each with its own
    sensing stage or none) under ``controller`` through tt_batch_run: a key of :data:`BATCH_LAWS` in
    vector passes, any other law as each world's own tt_controller, built by ``make(core, scenario)``
    (default: the core law of that name).

    ``windows(scenario)`` gives (ResponseWindow list, settling band, recovery band [deg], envelope
    [s]) for the engine to follow. Returns per scenario (tt_batch_result, [tt_batch_window_result]).
    A law parameter the core's check rejects raises ScenarioError naming the scenario field, as
    :func:`tiltri.simulate` does; a grid that differs between scenarios raises ValueError."""
    if len(scenarios) > SLICE:
        return [r for a in range(0, len(scenarios), SLICE)
                for r in run_batch(scenarios[a:a + SLICE], controller, precision, windows, make)]
    core = load(precision)
    world_t, result_t = core.T.by_c_name["tt_batch_world"], core.T.by_c_name["tt_batch_result"]
    wres_t = core.T.by_c_name["tt_batch_window_result"]
    _declare(core.lib, world_t, result_t)
    law = BATCH_LAWS[controller][0] if controller in BATCH_LAWS and make is None else TT_BATCH_CONTROLLER
    n = len(scenarios)
    worlds, results, keep, wins = (world_t * n)(), (result_t * n)(), [], []
    for i, s in enumerate(scenarios):
        if s.plant != "attitude":
            raise ValueError(f"scenario {s.name!r}: the batch engine runs the torque-level plant")
        if make is not None:
            ctrl, _ = make(core, s)
        else:
            ctrl, _ = core.setup_law(controller, s)  # the core's check, ScenarioError naming the field
        sens = core.setup_sensing(s)
        sp, pp = sim_params(s), plant_params(s)
        wd = worlds[i]
        wd.sim, wd.plant = C.addressof(sp), C.addressof(pp)
        if law == TT_BATCH_CONTROLLER:
            wd.controller = C.addressof(ctrl)
        else:
            wd.law = C.addressof(ctrl._keep[0])
        if sens is not None:
            wd.sensing = C.addressof(sens)
        wd.x0[:] = tuple(float(v) for v in s.initial_state[:7])
        spec = windows(s) if windows is not None else ([], 0.0, 0.0, 0.0)
        arr, out = _windows(core, *spec), (wres_t * max(len(spec[0]), 1))()
        wd.n_windows, wd.windows, wd.window_results = len(spec[0]), C.addressof(arr), C.addressof(out)
        keep.append((sp, pp, ctrl, sens, arr))
        wins.append((out, len(spec[0])))
    work = (C.c_double * ((core.lib.tt_batch_work_size() + 7) // 8))()
    status = core.lib.tt_batch_run(law, n, worlds, results, work, C.sizeof(work))
    if status != Status.OK:
        raise ValueError(f"tt_batch_run refused the batch ({status}): its scenarios must share "
                         "simulation.plant_step_s, controller_period_s and duration_s, and the network's shape")
    return [(r, list(out)[:m]) for r, (out, m) in zip(results, wins, strict=True)]


def report_of(r: Any) -> Report:
    """A tt_sim_report with a batch result's outcome (tiltri.simulate's reasons read it)."""
    rep = Report()
    rep.status, rep.rows, rep.t_stop, rep.nonfinite = r.status, r.rows, r.t_stop, r.nonfinite
    rep.x_stop[: len(r.x_stop)] = tuple(r.x_stop)
    return rep
