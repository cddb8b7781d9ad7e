"""Performance indices computed from result arrays (never by re-running anything).

All integrals use the trapezoidal rule over the logged samples.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["Metrics", "compute_metrics", "METRIC_NAMES"]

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
