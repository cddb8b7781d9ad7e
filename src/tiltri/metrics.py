"""Performance indices computed from result arrays (never by re-running anything).

All integrals use the trapezoidal rule over the logged samples.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["Metrics", "compute_metrics", "METRIC_NAMES", "VehicleMetrics", "vehicle_metrics", "VEHICLE_METRIC_NAMES",
           "CRASH_ALTITUDE_LOST_M", "CRASH_TILT_DEG"]

METRIC_NAMES = ("ise_rad2s", "ise_deg2s", "iae", "itae", "energy", "chattering")


@dataclass(frozen=True)
class Metrics:
    """Tracking and effort indices of one run.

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
    """

    ise_rad2s: float
    ise_deg2s: float
    iae: float
    itae: float
    energy: float
    chattering: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def compute_metrics(t: np.ndarray, e1: np.ndarray, u: np.ndarray) -> Metrics:
    """Metrics from sampled signals.

    Parameters
    ----------
    t : ndarray, shape (n,) [s]
    e1 : ndarray, shape (n, 3) [rad]
    u : ndarray, shape (n, 3) [N m]
    """
    t, e1, u = np.asarray(t, float), np.asarray(e1, float), np.asarray(u, float)
    if len(t) < 2:
        nan = float("nan")
        return Metrics(nan, nan, nan, nan, nan, nan)
    # row sums over the 3 axes by einsum / matmul: numpy's axis-1 reductions of (n, 3) arrays are slow
    ise = float(np.trapezoid(np.einsum("ij,ij->i", e1, e1), t))
    abs_e = np.abs(e1) @ np.ones(e1.shape[1])
    duration = float(t[-1] - t[0])
    return Metrics(
        ise_rad2s=ise,
        ise_deg2s=ise * (180.0 / np.pi) ** 2,
        iae=float(np.trapezoid(abs_e, t)),
        itae=float(np.trapezoid(t * abs_e, t)),
        energy=float(np.trapezoid(np.einsum("ij,ij->i", u, u), t)),
        chattering=float(np.abs(np.diff(u, axis=0)).sum() / duration),
    )


VEHICLE_METRIC_NAMES = ("saturated_fraction", "alloc_error_max_n_m", "altitude_lost_m", "crashed")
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
        The run diverged, lost more than ``CRASH_ALTITUDE_LOST_M`` of altitude, or rolled or
        pitched beyond ``CRASH_TILT_DEG``.
    """

    saturated_fraction: float
    alloc_error_max_n_m: float
    altitude_lost_m: float
    crashed: bool

    def as_dict(self) -> dict[str, float | bool]:
        return asdict(self)


def vehicle_metrics(Z: np.ndarray, position: np.ndarray, alloc_error: np.ndarray, saturated: np.ndarray,
                    completed: bool = True) -> VehicleMetrics:
    """Vehicle indices from sampled signals: Z (n, 3) [rad], position (n, 3) NED [m],
    alloc_error (n, 4) [N, N m], saturated (n,) 0/1."""
    Z, position = np.asarray(Z, float), np.asarray(position, float)
    err = np.asarray(alloc_error, float)[:, 1:]
    lost = float(max(0.0, np.max(position[:, 2] - position[0, 2]))) if len(position) else 0.0
    tilt = float(np.rad2deg(np.max(np.abs(Z[:, :2])))) if len(Z) else 0.0
    return VehicleMetrics(
        saturated_fraction=float(np.mean(saturated)) if len(saturated) else float("nan"),
        alloc_error_max_n_m=float(np.max(np.sqrt(np.einsum("ij,ij->i", err, err)))) if len(err) else float("nan"),
        altitude_lost_m=lost,
        crashed=bool(not completed or lost > CRASH_ALTITUDE_LOST_M or tilt > CRASH_TILT_DEG),
    )
