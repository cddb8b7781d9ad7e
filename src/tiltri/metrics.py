"""Performance indices computed from result arrays (never by re-running anything).

All integrals use the trapezoidal rule over the logged samples. The step-response and recovery
indices (:data:`RESPONSE_METRIC_NAMES`) are defined in ``docs/metrics.md``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["Metrics", "compute_metrics", "METRIC_NAMES", "RESPONSE_METRIC_NAMES", "step_response", "recovery_time",
           "ResponseWindow", "response_windows", "response_indices", "SETTLING_BAND", "RECOVERY_BAND_DEG",
           "RECOVERY_ENVELOPE_S", "VehicleMetrics", "vehicle_metrics", "VEHICLE_METRIC_NAMES",
           "CRASH_ALTITUDE_LOST_M", "CRASH_TILT_DEG"]

METRIC_NAMES = ("ise_rad2s", "ise_deg2s", "iae", "itae", "energy", "chattering")
_AXES = ("roll", "pitch", "yaw")
#: what practitioners report beside the paper's indices: per-axis ISE, overshoot and 2 % settling
#: time of the set-point changes, and the recovery after fault onsets (docs/metrics.md)
RESPONSE_METRIC_NAMES = (tuple(f"ise_{a}_deg2s" for a in _AXES) + tuple(f"overshoot_{a}_pct" for a in _AXES)
                         + ("overshoot_max_pct",) + tuple(f"settling_{a}_s" for a in _AXES)
                         + ("settling_max_s", "recovery_s"))
SETTLING_BAND = 0.02       #: settled: |y - b| within this fraction of the step size |b - a|
RECOVERY_BAND_DEG = 0.5    #: recovered: max_i |e1_i| within the larger of this [deg] ...
RECOVERY_ENVELOPE_S = 1.0  #: ... and the largest max_i |e1_i| over this long before the onset [s]
_NAN = float("nan")
_MIN_STEP_RAD = 1e-9       #: an axis whose set-point moves less than this has no step


@dataclass(frozen=True)
class Metrics:
    """Tracking and effort indices of one run.

    The first six are the paper's (Tables 1 and 2). The rest are what practitioners report
    beside them (docs/metrics.md); NaN where they do not apply: no set-point change on that axis
    (a trajectory command has none), no fault onset, a run that diverged.

    Attributes
    ----------
    ise_rad2s : float
        ISE = integral of |e1|^2 dt [rad^2 s] (Table 1 of the paper).
    ise_deg2s : float
        The same in [deg^2 s].
    iae : float
        Integral of sum_i |e1_i| dt [rad s].
    itae : float
        Integral of t sum_i |e1_i| dt [rad s^2].
    energy : float
        Control energy, integral of |u|^2 dt [N^2 m^2 s].
    chattering : float
        Total variation of u per second, sum_k sum_i |u_i[k+1] - u_i[k]| / T [N m / s].
    ise_roll_deg2s, ise_pitch_deg2s, ise_yaw_deg2s : float
        Integral of e1_i^2 dt per axis [deg^2 s]; they add up to ``ise_deg2s``.
    overshoot_roll_pct, overshoot_pitch_pct, overshoot_yaw_pct : float
        Per axis, the largest overshoot over the set-point changes of that axis: how far the
        attitude goes past the new set-point, in % of the step size [%] (0 if it never passes it).
    overshoot_max_pct : float
        The largest of them [%].
    settling_roll_s, settling_pitch_s, settling_yaw_s : float
        Per axis, the longest 2 % settling time over its set-point changes: from the change until
        |y - b| stays within 2 % of |b - a| up to the next change or the end [s]; NaN if after
        some change it never does.
    settling_max_s : float
        The longest of them [s] (NaN if any change never settles).
    recovery_s : float
        The longest recovery time over the fault onsets [s] (NaN without onsets or if one never
        recovers).
    fault_onsets_s : tuple of float
        The fault onsets inside the run [s].
    recovery_times_s : tuple of float
        Per onset, the time until max_i |e1_i| returns to and stays within the larger of
        ``RECOVERY_BAND_DEG`` and its largest value over the ``RECOVERY_ENVELOPE_S`` before the
        onset, up to the next onset or set-point change or the end [s]; 0 if it never leaves that
        band, NaN if it is outside it at the end.
    """

    ise_rad2s: float
    ise_deg2s: float
    iae: float
    itae: float
    energy: float
    chattering: float
    ise_roll_deg2s: float = _NAN
    ise_pitch_deg2s: float = _NAN
    ise_yaw_deg2s: float = _NAN
    overshoot_roll_pct: float = _NAN
    overshoot_pitch_pct: float = _NAN
    overshoot_yaw_pct: float = _NAN
    overshoot_max_pct: float = _NAN
    settling_roll_s: float = _NAN
    settling_pitch_s: float = _NAN
    settling_yaw_s: float = _NAN
    settling_max_s: float = _NAN
    recovery_s: float = _NAN
    fault_onsets_s: tuple[float, ...] = ()
    recovery_times_s: tuple[float, ...] = ()

    def as_dict(self) -> dict[str, float | list[float]]:
        """Every index by name; the two per-onset tuples as lists."""
        d = asdict(self)
        d["fault_onsets_s"], d["recovery_times_s"] = list(self.fault_onsets_s), list(self.recovery_times_s)
        return d


def _settled_from(t: np.ndarray, outside: np.ndarray, t0: float) -> float:
    """Time from t0 until the samples stay inside: after the last sample outside; NaN if the
    last one is outside, the first sample's time if none is (t, outside: the window's samples)."""
    if outside[-1]:
        return _NAN
    out = np.flatnonzero(outside)
    return float(t[out[-1] + 1] - t0) if len(out) else float(t[0] - t0)


def step_response(t: np.ndarray, y: np.ndarray, t_step: float, a: float, b: float, t_end: float = np.inf,
                  band: float = SETTLING_BAND) -> tuple[float, float]:
    """Overshoot [%] and settling time [s] of one axis after its set-point changes from a to b at
    t_step: over the samples t_step < t <= t_end (the change holds until the next one).

    Parameters
    ----------
    t : ndarray, shape (n,) [s]
    y : ndarray, shape (n,)
        The response (the attitude of that axis) [rad, or any unit of a and b].
    band : float
        Settled when |y - b| <= band |b - a|.

    Returns
    -------
    overshoot : float
        100 max(0, max((y - b) sign(b - a))) / |b - a| [%].
    settling : float
        Time after t_step from which |y - b| <= band |b - a| for every later sample of the
        window [s]; NaN if the last sample is outside (never settled).
    Both NaN when |b - a| < 1e-9 or no sample falls in the window.
    """
    t, y = np.asarray(t, float), np.asarray(y, float)
    d = b - a
    w = (t > t_step) & (t <= t_end)
    if not abs(d) >= _MIN_STEP_RAD or not w.any():
        return _NAN, _NAN
    tw, yw = t[w], y[w]
    overshoot = 100.0 * max(0.0, float(np.max((yw - b) * np.sign(d)))) / abs(d)
    return overshoot, _settled_from(tw, np.abs(yw - b) > band * abs(d), t_step)


def recovery_time(t: np.ndarray, e1: np.ndarray, onset: float, t_end: float = np.inf,
                  band_deg: float = RECOVERY_BAND_DEG, envelope_s: float = RECOVERY_ENVELOPE_S) -> float:
    """Time from a fault onset until the attitude error returns to and stays within its band [s].

    The error is max_i |e1_i| [deg]; the band the larger of ``band_deg`` and the largest error over
    the ``envelope_s`` before the onset (the pre-fault envelope). Over the samples
    onset <= t < t_end: 0 if the error never leaves the band, NaN if it is outside at the last one.
    """
    t = np.asarray(t, float)
    err = np.rad2deg(np.max(np.abs(np.asarray(e1, float)), axis=1))
    pre = (t >= onset - envelope_s) & (t < onset)
    band = max(band_deg, float(err[pre].max())) if pre.any() else band_deg
    w = (t >= onset) & (t < t_end)
    if not w.any():
        return _NAN
    outside = err[w] > band
    return 0.0 if not outside.any() else _settled_from(t[w], outside, onset)


def _worst(values: list[float]) -> float:
    """The largest value, NaN if any is NaN (never settled) or there is none."""
    return float(np.max(values)) if values else _NAN


@dataclass(frozen=True)
class ResponseWindow:
    """One window a response index is taken over: a set-point change of one axis (``kind`` "step",
    overshoot and settling time over t0 < t <= t1) or a fault onset (``kind`` "recovery", recovery
    time over t0 <= t < t1). The core's batch engine follows the same windows (tt_batch_window)."""

    kind: str
    axis: int          #: the step's axis, 0..2 (-1 for a recovery)
    t0: float          #: the change or the onset [s]
    t1: float          #: the window's end: the next change or onset, or inf [s]
    a: float = _NAN    #: the step's set-point before [rad]
    b: float = _NAN    #: and after [rad]


def response_windows(setpoints: tuple[np.ndarray, np.ndarray] | None, fault_onsets: tuple[float, ...],
                     t_first: float, t_last: float) -> list[ResponseWindow]:
    """The windows of :func:`compute_metrics`' response indices for a run logged from t_first to
    t_last: per axis, each set-point change that moves it by at least 1e-9 rad, up to the next
    change or fault onset; each fault onset inside (t_first, t_last), up to the next onset or change."""
    windows: list[ResponseWindow] = []
    changes: list[float] = []
    if setpoints is not None:
        times, values = (np.asarray(x, float) for x in setpoints)
        changes = [float(x) for x in times]
        cuts = sorted(changes + [float(x) for x in fault_onsets])
        for i in range(len(_AXES)):
            for j, ts in enumerate(times):
                t_end = min((x for x in cuts if x > ts), default=np.inf)  # the next change or fault onset
                if abs(values[j + 1, i] - values[j, i]) < _MIN_STEP_RAD:
                    continue
                windows.append(ResponseWindow("step", i, float(ts), float(t_end), float(values[j, i]),
                                              float(values[j + 1, i])))
    onsets = sorted(float(x) for x in fault_onsets if t_first < x < t_last)
    for k, onset in enumerate(onsets):
        later = [x for x in onsets[k + 1:] + changes if x > onset]
        windows.append(ResponseWindow("recovery", -1, onset, float(min(later, default=np.inf))))
    return windows


def response_indices(windows: list[ResponseWindow], values: list, steps: bool) -> dict:
    """The response indices of :class:`Metrics` from each window's value: a step window's
    (overshoot [%], settling [s]), None when no sample fell in it; a recovery window's time [s].
    ``steps``: the command has set-points (the overshoot and settling indices apply)."""
    out: dict = {}
    if steps:
        over_all, settle_all = [], []
        for i, axis in enumerate(_AXES):
            pairs = [v for w, v in zip(windows, values, strict=True) if w.kind == "step" and w.axis == i
                     and v is not None]
            over, settle = [o for o, _ in pairs], [st for _, st in pairs]
            out[f"overshoot_{axis}_pct"], out[f"settling_{axis}_s"] = _worst(over), _worst(settle)
            over_all += over
            settle_all += settle
        out["overshoot_max_pct"], out["settling_max_s"] = _worst(over_all), _worst(settle_all)
    rec = [(w.t0, v) for w, v in zip(windows, values, strict=True) if w.kind == "recovery"]
    if rec:
        out["fault_onsets_s"], out["recovery_times_s"] = tuple(o for o, _ in rec), tuple(v for _, v in rec)
        out["recovery_s"] = _worst([v for _, v in rec])
    return out


def _response(t, e1, y_d, setpoints, fault_onsets) -> dict:
    setpoints = setpoints if y_d is not None else None
    windows = response_windows(setpoints, fault_onsets, t[0], t[-1])
    y = None if setpoints is None else np.asarray(y_d, float) + e1  # the attitude, Z = y_d + e1
    values: list = []
    for w in windows:
        if w.kind == "step":
            o, st = step_response(t, y[:, w.axis], w.t0, w.a, w.b, w.t1)
            values.append((o, st) if o == o else None)  # None: a window without samples
        else:
            values.append(recovery_time(t, e1, w.t0, w.t1))
    return response_indices(windows, values, setpoints is not None)


def compute_metrics(t: np.ndarray, e1: np.ndarray, u: np.ndarray, *, y_d: np.ndarray | None = None,
                    setpoints: tuple[np.ndarray, np.ndarray] | None = None,
                    fault_onsets: tuple[float, ...] = ()) -> Metrics:
    """Metrics from sampled signals.

    Parameters
    ----------
    t : ndarray, shape (n,) [s]
    e1 : ndarray, shape (n, 3) [rad]
    u : ndarray, shape (n, 3) [N m]
    y_d : ndarray, shape (n, 3), optional
        The command [rad]; with ``setpoints``, the response y = y_d + e1 gives the overshoot and
        settling indices.
    setpoints : (times (m,) [s], values (m + 1, 3) [rad]), optional
        The command's set-point changes (:attr:`Scenario.setpoints`); None for a trajectory.
    fault_onsets : sequence of float
        Fault onset times [s] (:attr:`Scenario.fault_onsets`); those inside (t[0], t[-1]) count.
    """
    t, e1, u = np.asarray(t, float), np.asarray(e1, float), np.asarray(u, float)
    if len(t) < 2:
        nan = float("nan")
        return Metrics(nan, nan, nan, nan, nan, nan)
    # row sums over the 3 axes by einsum / matmul: numpy's axis-1 reductions of (n, 3) arrays are slow
    ise = float(np.trapezoid(np.einsum("ij,ij->i", e1, e1), t))
    abs_e = np.abs(e1) @ np.ones(e1.shape[1])
    duration = float(t[-1] - t[0])
    per_axis = np.trapezoid(e1 * e1, t, axis=0) * (180.0 / np.pi) ** 2
    return Metrics(
        ise_rad2s=ise,
        ise_deg2s=ise * (180.0 / np.pi) ** 2,
        iae=float(np.trapezoid(abs_e, t)),
        itae=float(np.trapezoid(t * abs_e, t)),
        energy=float(np.trapezoid(np.einsum("ij,ij->i", u, u), t)),
        chattering=float(np.abs(np.diff(u, axis=0)).sum() / duration),
        **{f"ise_{a}_deg2s": float(per_axis[i]) for i, a in enumerate(_AXES)},
        **_response(t, e1, y_d, setpoints, fault_onsets),
    )


VEHICLE_METRIC_NAMES = ("saturated_fraction", "alloc_error_max_n_m", "altitude_lost_m", "crashed", "energy_wh",
                        "voltage_min_v")
CRASH_ALTITUDE_LOST_M = 2.0  #: more altitude lost than this [m] is a crash
CRASH_TILT_DEG = 60.0        #: |roll| or |pitch| beyond this [deg] is a crash


@dataclass(frozen=True)
class VehicleMetrics:
    """What the rotor-level vehicle adds to the indices of a run.

    Attributes
    ----------
    saturated_fraction : float
        Fraction of the samples at which the allocator had to desaturate: some rotor speed or
        tilt was commanded at its limit [-].
    alloc_error_max_n_m : float
        Largest Euclidean norm of the allocator's torque error (achieved - demanded) [N m].
    altitude_lost_m : float
        Largest drop below the initial altitude, 0 if it never went lower [m].
    crashed : bool
        The run diverged or crashed into the ground, lost more than ``CRASH_ALTITUDE_LOST_M`` of
        altitude, or rolled or pitched beyond ``CRASH_TILT_DEG``; never for a run that landed.
    energy_wh : float
        Energy drawn from the battery, the integral of V I dt (trapezoid) [W h]; NaN without one.
    voltage_min_v : float
        The least pack voltage [V]; NaN without a battery.
    """

    saturated_fraction: float
    alloc_error_max_n_m: float
    altitude_lost_m: float
    crashed: bool
    energy_wh: float = float("nan")
    voltage_min_v: float = float("nan")

    def as_dict(self) -> dict[str, float | bool]:
        return asdict(self)


def vehicle_metrics(Z: np.ndarray, position: np.ndarray, alloc_error: np.ndarray, saturated: np.ndarray,
                    completed: bool = True, landed: bool = False, t: np.ndarray | None = None,
                    battery_voltage: np.ndarray | None = None,
                    battery_current: np.ndarray | None = None) -> VehicleMetrics:
    """Vehicle indices from sampled signals: Z (n, 3) [rad], position (n, 3) NED [m],
    alloc_error (n, 4) [N, N m], saturated (n,) 0/1; a run that ``landed`` on the ground of its
    [world] did not crash."""
    Z, position = np.asarray(Z, float), np.asarray(position, float)
    err = np.asarray(alloc_error, float)[:, 1:]
    lost = float(max(0.0, np.max(position[:, 2] - position[0, 2]))) if len(position) else 0.0
    tilt = float(np.rad2deg(np.max(np.abs(Z[:, :2])))) if len(Z) else 0.0
    return VehicleMetrics(
        saturated_fraction=float(np.mean(saturated)) if len(saturated) else float("nan"),
        alloc_error_max_n_m=float(np.max(np.sqrt(np.einsum("ij,ij->i", err, err)))) if len(err) else float("nan"),
        altitude_lost_m=lost,
        crashed=bool(not landed and (not completed or lost > CRASH_ALTITUDE_LOST_M or tilt > CRASH_TILT_DEG)),
        **({} if battery_voltage is None or t is None or not len(t) else {
            "energy_wh": float(np.trapezoid(np.asarray(battery_voltage) * np.asarray(battery_current), t)) / 3600.0,
            "voltage_min_v": float(np.min(battery_voltage))}),
    )
