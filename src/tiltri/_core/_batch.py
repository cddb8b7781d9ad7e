"""The batch engine of the core (tt_batch.h): many torque-level scenarios under one of the paper's
laws in one call, each run's outcome and trapezoid indices accumulated in C (no time series)."""

from __future__ import annotations

import ctypes as C
from typing import Any

from ._binding import load, plant_params, sim_params
from ._registry import Report, Status

#: the laws the engine runs, by registry name: (tt_batch_law, cuc)
BATCH_LAWS = {"rastc": (1, 1), "rastc_nocuc": (1, 0), "smc": (0, 0)}


def _declare(lib: C.CDLL, world: type, result: type) -> None:
    if getattr(lib, "_batch_declared", False):
        return
    lib.tt_batch_work_size.restype, lib.tt_batch_work_size.argtypes = C.c_ulong, []
    lib.tt_batch_run.restype = C.c_int
    lib.tt_batch_run.argtypes = [C.c_int, C.c_long, C.POINTER(world), C.POINTER(result), C.c_void_p, C.c_ulong]
    lib._batch_declared = True


def run_batch(scenarios: list[Any], controller: str, precision: str = "float64") -> list[Any]:
    """Run every scenario (the paper's torque-level plant, perfect sensing, all on one time grid)
    under ``controller`` (a key of :data:`BATCH_LAWS`) through tt_batch_run.

    Returns one tt_batch_result per scenario (status, rows, t_stop, x_stop, nonfinite and the
    indices of tt_batch.h). A law parameter the core's check rejects raises ScenarioError naming the
    scenario field, as :func:`tiltri.simulate` does; a grid that differs between scenarios raises
    ValueError."""
    if controller not in BATCH_LAWS:
        raise ValueError(f"the batch engine runs {', '.join(BATCH_LAWS)}, not {controller!r}")
    core = load(precision)
    world_t, result_t = core.T.by_c_name["tt_batch_world"], core.T.by_c_name["tt_batch_result"]
    _declare(core.lib, world_t, result_t)
    n = len(scenarios)
    worlds, results, keep = (world_t * n)(), (result_t * n)(), []
    for i, s in enumerate(scenarios):
        if s.plant != "attitude" or s.sensors is not None or s.estimator is not None:
            raise ValueError(f"scenario {s.name!r}: the batch engine runs the torque-level plant with perfect "
                             "sensing only")
        ctrl, _ = core.setup_law(controller, s)  # the core's check, ScenarioError naming the field
        params = ctrl._keep[0]
        sp, pp = sim_params(s), plant_params(s)
        worlds[i].sim, worlds[i].plant, worlds[i].law = C.addressof(sp), C.addressof(pp), C.addressof(params)
        worlds[i].x0[:] = tuple(float(v) for v in s.initial_state[:7])
        keep.append((sp, pp, ctrl))
    work = (C.c_double * ((core.lib.tt_batch_work_size() + 7) // 8))()
    status = core.lib.tt_batch_run(BATCH_LAWS[controller][0], n, worlds, results, work, C.sizeof(work))
    if status != Status.OK:
        raise ValueError(f"tt_batch_run refused the batch ({status}): its scenarios must share "
                         "simulation.plant_step_s, controller_period_s and duration_s, and the network's shape")
    return list(results)


def report_of(r: Any) -> Report:
    """A tt_sim_report with a batch result's outcome (tiltri.simulate's reasons read it)."""
    rep = Report()
    rep.status, rep.rows, rep.t_stop, rep.nonfinite = r.status, r.rows, r.t_stop, r.nonfinite
    rep.x_stop[: len(r.x_stop)] = tuple(r.x_stop)
    return rep
