"""Time series out: a :class:`~tiltri.simulate.Result` as a pandas DataFrame, and written to
Parquet, CSV, MATLAB (``.mat``) or MCAP (``.mcap``, for Foxglove and PlotJuggler; layout in
``tiltri.export_mcap``) with every logged signal, its unit and the run's metadata.

Columns are named ``signal`` (scalars) or ``signal_label`` (one per component: ``Z_roll``,
``Omega_pitch``, ``wrench_T``, ``rotor_speed_2``); :data:`SIGNALS` gives each signal's unit and
component labels. Reading a file back gives the same numbers (CSV: 17 significant digits).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ._io import atomic_path

__all__ = ["SIGNALS", "SUFFIXES", "SUFFIX_TEXT", "to_pandas", "save_result", "read_result"]

#: the file types save_result writes and read_result reads, chosen by the file's suffix
SUFFIXES = (".parquet", ".csv", ".mat", ".mcap")
SUFFIX_TEXT = ", ".join(SUFFIXES[:-1]) + " or " + SUFFIXES[-1]

_AXES = ("roll", "pitch", "yaw")
_ROTORS = ("0", "1", "2")
_NAV_SCALARS = ("gnss_north", "gnss_east", "gnss_down", "gnss_v_north", "gnss_v_east", "gnss_v_down", "baro", "heading")
_WRENCH = ("T", "roll", "pitch", "yaw")

#: signal -> (unit, component labels or None for a scalar)
SIGNALS: dict[str, tuple[str, tuple[str, ...] | None]] = {
    "t": ("s", None), "Z": ("rad", _AXES), "Omega": ("rad/s", _AXES), "zeta": ("-", None),
    "y_d": ("rad", _AXES), "u": ("N m", _AXES), "e1": ("rad", _AXES), "e2": ("rad/s", _AXES),
    "v": ("rad/s^2", _AXES), "th1_hat": ("-", None), "th2_hat": ("-", None), "r": ("-", None),
    "theta_norm": ("N m", None), "gyro": ("rad/s", _AXES), "attitude_estimate": ("rad", _AXES),
    "position": ("m", ("north", "east", "down")), "velocity": ("m/s", ("north", "east", "down")),
    "rotor_speed": ("rad/s", _ROTORS), "tilt": ("rad", _ROTORS), "thrust": ("N", _ROTORS),
    "wrench_cmd": ("N, N m", _WRENCH), "wrench": ("N, N m", _WRENCH), "alloc_error": ("N, N m", _WRENCH),
    "saturated": ("-", None), "wind": ("m/s", ("north", "east", "down")), "airspeed": ("m/s", None),
    "battery_voltage": ("V", None), "battery_current": ("A", None), "battery_soc": ("-", None),
    "motor_current": ("A", _ROTORS),
    "position_sp": ("m", ("north", "east", "down")), "eta_hat": ("-", _ROTORS), "fault_flags": ("-", None),
    "lost": ("-", None), "hover_thrust": ("N", None),
    "nav_position": ("m", ("north", "east", "down")), "nav_velocity": ("m/s", ("north", "east", "down")),
    "nav_attitude": ("rad", _AXES),
    "nav_std": ("rad, m/s, m", ("roll", "pitch", "yaw", "v_north", "v_east", "v_down", "north", "east", "down")),
    "nav_bias": ("m", ("gnss_north", "gnss_east", "gnss_down", "baro")),
    "nav_bias_std": ("m", ("gnss_north", "gnss_east", "gnss_down", "baro")),
    "nav_gnss_ratio": ("-", None), "nav_status": ("-", None),
    "nav_innov": ("m, m/s, m, rad", _NAV_SCALARS), "nav_ratio": ("-", _NAV_SCALARS),
}


def _columns(res) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    cols, units = {}, {}
    for name, (unit, labels) in SIGNALS.items():
        a = getattr(res, name, None)
        if a is None:
            continue
        a = np.asarray(a, dtype=float)
        if labels is None:
            cols[name], units[name] = a, unit
        else:
            for i, label in enumerate(labels):
                cols[f"{name}_{label}"], units[f"{name}_{label}"] = a[:, i], unit
    return cols, units


def _metadata(res) -> dict:
    from ._version import __version__

    return {"scenario": res.scenario, "controller": res.controller, "plant": res.plant, "status": res.status,
            "reason": res.reason, "t_stop": res.t_stop, "tiltri": __version__}


def to_pandas(res):
    """The run's logged signals as a DataFrame, one row per controller sample; ``df.attrs`` holds
    ``units`` (column -> unit) and ``metadata`` (scenario, controller, plant, status, version)."""
    import pandas as pd

    cols, units = _columns(res)
    df = pd.DataFrame(cols)
    df.attrs["units"], df.attrs["metadata"] = units, _metadata(res)
    return df


def save_result(res, path: str | Path, compact: bool = False) -> Path:
    """Write every logged signal with its unit and the run's metadata, by suffix: ``.parquet``
    (units and metadata in the schema's metadata), ``.csv`` (a ``# tiltri:`` JSON line of units and
    metadata, then the table), ``.mat`` (one matrix per signal, plus ``units`` and ``metadata``)
    or ``.mcap`` (one JSON-encoded channel per signal, the unit in its schema and metadata, the
    run's metadata in a Metadata record: ``tiltri.export_mcap``). Written atomically.

    ``compact`` (Parquet only): the same numbers in 55 to 60 % of the bytes, zstd-compressed with
    the byte-stream-split encoding of floats (read by pyarrow, pandas, polars, DuckDB; not by
    every older Parquet reader). The studies write their series so."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"{path}: the file type is chosen by its suffix: {SUFFIX_TEXT}, not {suffix!r}")
    cols, units = _columns(res)
    meta = _metadata(res)
    with atomic_path(path) as tmp:
        if suffix == ".parquet":
            import pyarrow as pa
            import pyarrow.parquet as pq

            table = pa.table(cols).replace_schema_metadata(
                {"tiltri.units": json.dumps(units), "tiltri.metadata": json.dumps(meta)})
            options = dict(compression="zstd", use_dictionary=False, column_encoding="BYTE_STREAM_SPLIT") \
                if compact else {}
            pq.write_table(table, tmp, **options)
        elif suffix == ".mcap":
            from . import export_mcap
            from ._version import __version__

            with open(tmp, "wb") as fh:
                export_mcap.write(fh, {name: getattr(res, name) for name in SIGNALS if getattr(res, name, None) is not None},
                                  SIGNALS, meta, library=f"tiltri {__version__}")
        elif suffix == ".csv":
            names = list(cols)
            data = np.column_stack([cols[n] for n in names])
            with open(tmp, "w", encoding="utf-8") as fh:
                fh.write("# tiltri: " + json.dumps({"units": units, "metadata": meta}) + "\n")
                fh.write(",".join(names) + "\n")
                np.savetxt(fh, data, delimiter=",", fmt="%.17g")
        else:
            from scipy.io import savemat

            mat = {name: np.asarray(getattr(res, name), float) for name in SIGNALS if getattr(res, name, None) is not None}
            mat["units"] = {name: SIGNALS[name][0] for name in mat}
            mat["metadata"] = {k: ("" if v is None else v) for k, v in meta.items()}
            savemat(tmp, mat, oned_as="column")
    return path


def _from_mat(path: Path):
    """A ``.mat`` of save_result as the same DataFrame as its ``.parquet``: one column per component,
    in SIGNALS' order, the units per column and the metadata."""
    import pandas as pd
    from scipy.io import loadmat

    mat = loadmat(path, simplify_cells=True)
    cols, units = {}, {}
    for name, (unit, labels) in SIGNALS.items():
        if name not in mat:
            continue
        a = np.asarray(mat[name], dtype=float)
        if labels is None:
            cols[name], units[name] = a.reshape(-1), unit
        else:
            a = a.reshape(len(a), -1)
            for i, label in enumerate(labels):
                cols[f"{name}_{label}"], units[f"{name}_{label}"] = a[:, i], unit
    def value(v):  # MATLAB gives an empty string back as an empty array, and has no None (saved as "")
        if isinstance(v, np.ndarray) and v.size == 0:
            return ""
        return v.item() if isinstance(v, (np.generic, np.ndarray)) else v

    meta = {k: value(v) for k, v in dict(mat.get("metadata", {})).items()}
    df = pd.DataFrame(cols)
    df.attrs["units"], df.attrs["metadata"] = units, meta
    return df


def read_result(path: str | Path):
    """Read a ``.parquet``, ``.csv``, ``.mat`` or ``.mcap`` written by :func:`save_result` back as a DataFrame
    with ``attrs["units"]`` (column -> unit) and ``attrs["metadata"]``: the same columns and
    numbers whichever the format."""
    import pandas as pd

    path = Path(path)
    if path.suffix.lower() == ".mat":
        return _from_mat(path)
    if path.suffix.lower() == ".mcap":
        from . import export_mcap

        cols, units, meta = export_mcap.read(path, SIGNALS)
        df = pd.DataFrame(cols)
        df.attrs["units"], df.attrs["metadata"] = units, meta
        return df
    if path.suffix.lower() == ".parquet":
        import pyarrow.parquet as pq

        table = pq.read_table(path)
        meta = table.schema.metadata or {}
        df = table.to_pandas()
        df.attrs["units"] = json.loads(meta[b"tiltri.units"])
        df.attrs["metadata"] = json.loads(meta[b"tiltri.metadata"])
        return df
    with open(path, encoding="utf-8") as fh:
        head = json.loads(fh.readline().removeprefix("# tiltri: "))
        df = pd.read_csv(fh)  # the default parser round-trips 17 significant digits
    df.attrs.update(head)
    return df
