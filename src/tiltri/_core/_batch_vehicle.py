"""The vehicle's batch engine of the core (tt_batch_vehicle.h): many rotor-level vehicle scenarios
(attitude flight or the position flight stack, the navigation filter, sensing stages), each under a
law of the core, in one call; each run's outcome and trapezoid indices accumulated in C (no time
series)."""

from __future__ import annotations

import ctypes as C
from typing import Any, Callable

from ._batch import SLICE, _windows
from ._binding import load, sim_params, vehicle_params
from ._registry import Status


def _declare(lib: C.CDLL, world: type, result: type) -> None:
    if getattr(lib, "_batch_vehicle_declared", False):
        return
    lib.tt_batch_vehicle_work_size.restype, lib.tt_batch_vehicle_work_size.argtypes = C.c_ulong, []
    lib.tt_batch_vehicle_run.restype = C.c_int
    lib.tt_batch_vehicle_run.argtypes = [C.c_long, C.POINTER(world), C.POINTER(result), C.c_void_p, C.c_ulong]
    lib._batch_vehicle_declared = True


def run_vehicle_batch(scenarios: list[Any], controller: str, precision: str = "float64",
                      windows: Callable[[Any], tuple[list[Any], float, float, float]] | None = None,
                      make: Callable[[Any, Any], Any] | None = None) -> list[Any]:
    """Run every scenario (the rotor-level vehicle under its flight software: attitude flight or the
    position flight stack, on the true state or the navigation filter, with perfect sensing or its
    own sensing stage; all on one time grid) under ``controller`` (a law of the core's registry, by
    name) through tt_batch_vehicle_run.

    ``windows`` and ``make`` as for :func:`run_batch` (the response windows to follow, the law's
    tt_controller of a scenario; default: the core law ``controller``). Returns per scenario
    (tt_batch_vehicle_result, [tt_batch_window_result]): status, rows, t_stop, x_stop, nonfinite,
    the indices of tt_batch_vehicle.h and the windows' results. The law's, the flight software's,
    the sensing stage's and the vehicle's checks raise ScenarioError as :func:`tiltri.simulate`
    does; a scenario on another plant, or a grid that differs between scenarios, raises ValueError."""
    if len(scenarios) > SLICE:
        return [r for a in range(0, len(scenarios), SLICE)
                for r in run_vehicle_batch(scenarios[a:a + SLICE], controller, precision, windows, make)]
    core = load(precision)
    if make is None and controller not in core.laws:
        raise ValueError(f"unknown controller {controller!r}; the core has {', '.join(core.laws)}")
    world_t = core.T.by_c_name["tt_batch_vehicle_world"]
    result_t = core.T.by_c_name["tt_batch_vehicle_result"]
    _declare(core.lib, world_t, result_t)
    n = len(scenarios)
    wres_t = core.T.by_c_name["tt_batch_window_result"]
    worlds, results, keep, wins = (world_t * n)(), (result_t * n)(), [], []
    for i, s in enumerate(scenarios):
        if s.plant != "vehicle":
            raise ValueError(f"scenario {s.name!r}: the vehicle's batch engine runs the rotor-level vehicle")
        ctrl, _ = make(core, s) if make is not None else core.setup_law(controller, s)  # ScenarioError naming the field
        act = core.setup_actuation(s)  # the flight software's and the vehicle's checks
        sens = core.setup_sensing(s)
        fcs, fcs_state = act._keep
        sp, vp = sim_params(s), vehicle_params(s)
        w = worlds[i]
        w.sim, w.vehicle, w.fcs, w.fcs_state = (C.addressof(sp), C.addressof(vp), C.addressof(fcs),
                                                C.addressof(fcs_state))
        w.law = C.addressof(ctrl)
        if sens is not None:
            w.sensing = C.addressof(sens)
        w.x0[:] = tuple(float(v) for v in s.initial_state)
        spec = windows(s) if windows is not None else ([], 0.0, 0.0, 0.0)
        arr, out = _windows(core, *spec), (wres_t * max(len(spec[0]), 1))()
        w.n_windows, w.windows, w.window_results = len(spec[0]), C.addressof(arr), C.addressof(out)
        keep.append((sp, vp, act, sens, ctrl, arr))
        wins.append((out, len(spec[0])))
    work = (C.c_double * ((core.lib.tt_batch_vehicle_work_size() + 7) // 8))()
    status = core.lib.tt_batch_vehicle_run(n, worlds, results, work, C.sizeof(work))
    if status != Status.OK:
        raise ValueError(f"tt_batch_vehicle_run refused the batch ({status}): its scenarios must share "
                         "simulation.plant_step_s, controller_period_s and duration_s")
    return [(r, list(out)[:m]) for r, (out, m) in zip(results, wins, strict=True)]
