"""Attitude trajectories from CSV files: reading, checking and the cubic spline the core evaluates.

A trajectory file has a header row naming four columns, in this order: the time ``t`` (or
``t_s``) in seconds and the angles ``phi``, ``theta``, ``psi``, either bare (the unit is then
the scenario's ``command.csv_units``) or with the unit in the name (``phi_deg``, ``phi_rad``;
the three agree). Blank lines and lines starting with ``#`` are skipped. Times are strictly
increasing; there are at least two rows and every value is finite, with |theta| < 90 deg.

The rows are joined by a C2 cubic spline (:class:`scipy.interpolate.CubicSpline`) per axis, so
that the command, its rate and its acceleration, which the laws read, are all continuous
between the first and the last row. Its end conditions (``command.boundary``):

* ``"clamped"`` (the default): zero rate at the first and the last row, so the command leaves
  and joins the holds before and after the file without a jump in rate;
* ``"natural"``: zero acceleration at both ends;
* ``"not-a-knot"``: the third derivative is continuous across the second and the next-to-last
  rows (scipy's default).

Before the first row the command holds the first row's attitude and after the last row the
last row's, with zero rate and acceleration. There is no limit on the number of rows: the core
reads the coefficients from memory this module owns (``tt_command.t_knot``, ``tt_command.coef``).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["Trajectory", "read_trajectory_csv", "spline_coefficients", "BOUNDARIES"]

#: the spline's end conditions, by scenario name, as scipy's ``bc_type``
BOUNDARIES = {"clamped": "clamped", "natural": "natural", "not-a-knot": "not-a-knot"}
_ANGLES = ("phi", "theta", "psi")


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A trajectory ready for the core.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Knot times, the file's rows [s].
    values : ndarray, shape (n, 3)
        The attitude at the knots [rad].
    coef : ndarray, shape (n - 1, 3, 4)
        Per interval and axis, the cubic's coefficients, highest power first:
        y = c0 h^3 + c1 h^2 + c2 h + c3 with h = t - t[i] [rad/s^3, rad/s^2, rad/s, rad].
    boundary : str
        The end condition (:data:`BOUNDARIES`).
    """

    t: np.ndarray
    values: np.ndarray
    coef: np.ndarray
    boundary: str

    def spline(self):
        """The same spline as a :class:`scipy.interpolate.CubicSpline` (to compare with the core)."""
        from scipy.interpolate import CubicSpline

        return CubicSpline(self.t, self.values, axis=0, bc_type=BOUNDARIES[self.boundary])


def spline_coefficients(t: np.ndarray, values: np.ndarray, boundary: str = "clamped") -> np.ndarray:
    """Coefficients (n - 1, 3, 4), C-contiguous, of the C2 cubic spline through (t, values)."""
    from scipy.interpolate import CubicSpline

    spline = CubicSpline(t, values, axis=0, bc_type=BOUNDARIES[boundary])
    return np.ascontiguousarray(np.transpose(spline.c, (1, 2, 0)), dtype=float)  # (4, n-1, 3) -> (n-1, 3, 4)


def _error(source: str, field: str, value, allowed: str, scenario: str):
    from .errors import ScenarioError

    return ScenarioError(source, field, value, f"{allowed} (command.csv of {scenario})")


def _header(names: list[str], units: str | None, path: str, scenario: str) -> str:
    """The unit of the angles, 'deg' or 'rad', from the header and the scenario's csv_units."""
    clean = [n.strip() for n in names]
    expect = "t (or t_s), phi, theta, psi, the angles bare or all with _deg or all with _rad"
    if len(clean) != 4 or clean[0] not in ("t", "t_s"):
        raise _error(path, "row 1 (header)", ",".join(clean), f"must name the four columns {expect}", scenario)
    suffixes = set()
    for name, angle in zip(clean[1:], _ANGLES, strict=True):
        if name == angle:
            suffixes.add("")
        elif name in (f"{angle}_deg", f"{angle}_rad"):
            suffixes.add(name[-3:])
        else:
            raise _error(path, "row 1 (header)", name, f"expected column {angle!r} ({expect})", scenario)
    if len(suffixes) > 1:
        raise _error(path, "row 1 (header)", ",".join(clean), "the three angles must carry the same unit", scenario)
    (header_unit,) = suffixes
    if header_unit and units and header_unit != units:
        raise _error(path, "row 1 (header)", ",".join(clean),
                     f"the header says {header_unit!r} but command.csv_units = {units!r}", scenario)
    unit = header_unit or units
    if not unit:
        raise _error(path, "row 1 (header)", ",".join(clean),
                     "the angles' unit is not stated: name the columns phi_deg, ... or phi_rad, ..., "
                     "or set command.csv_units = \"deg\" or \"rad\"", scenario)
    return unit


def read_trajectory_csv(path: str | Path, units: str | None = None, scenario: str = "<string>",
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Read and check a trajectory file: (t (n,) [s], attitude (n, 3) [rad]).

    Raises :class:`~tiltri.scenario.ScenarioError` naming the file, the row (its line in the
    file) and column, and the value.
    """
    path = str(path)
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            lines = [(k, row) for k, row in enumerate(csv.reader(fh), start=1)
                     if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")]
    except OSError as exc:
        raise _error(scenario, "command.csv", path, f"cannot be read ({exc.strerror})", scenario) from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise _error(path, "<file>", None, f"is not a UTF-8 CSV file ({exc})", scenario) from None
    if not lines:
        raise _error(path, "<file>", None, "is empty: expected a header row and at least two rows", scenario)
    (_, header), rows = lines[0], lines[1:]
    unit = _header(header, units, path, scenario)
    columns = ("t", *_ANGLES)
    if len(rows) < 2:
        raise _error(path, "<file>", f"{len(rows)} rows", "needs at least two rows of data after the header",
                     scenario)
    data = np.empty((len(rows), 4))
    for i, (line, row) in enumerate(rows):
        if len(row) != 4:
            raise _error(path, f"row {line}", ",".join(row), f"has {len(row)} columns; expected 4 ({', '.join(columns)})",
                         scenario)
        for j, cell in enumerate(row):
            try:
                x = float(cell)
            except ValueError:
                x = math.nan
            if not math.isfinite(x):
                raise _error(path, f"row {line}, column {columns[j]}", cell.strip(), "must be a finite number",
                             scenario)
            data[i, j] = x
    t = data[:, 0].copy()
    bad = np.flatnonzero(~(np.diff(t) > 0))
    if len(bad):
        i = int(bad[0]) + 1
        raise _error(path, f"row {rows[i][0]}, column t", rows[i][1][0].strip(),
                     f"times must be strictly increasing (the row before has t = {t[i - 1]:g} s)", scenario)
    angles = data[:, 1:] if unit == "rad" else np.deg2rad(data[:, 1:])
    pitch_bad = np.flatnonzero(~(np.abs(angles[:, 1]) < math.pi / 2))
    if len(pitch_bad):
        i = int(pitch_bad[0])
        raise _error(path, f"row {rows[i][0]}, column theta", rows[i][1][2].strip(),
                     "pitch must be in (-90, 90) deg (R(Z) of (2) is singular at 90 deg)", scenario)
    return t, np.ascontiguousarray(angles)


def load_trajectory(path: str | Path, units: str | None, boundary: str, scenario: str) -> Trajectory:
    """:func:`read_trajectory_csv` and the spline's coefficients."""
    t, values = read_trajectory_csv(path, units, scenario)
    return Trajectory(t=t, values=values, coef=spline_coefficients(t, values, boundary), boundary=boundary)
