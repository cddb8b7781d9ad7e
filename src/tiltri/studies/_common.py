"""What every study writes beside its figures: its tables (CSV and Markdown) and what a report
reads without running anything again (``tiltri report``, docs/report.md): ``series/*.parquet``,
every logged signal of every run, and ``manifest.json``; and where the bundled scenarios lie.
"""

from __future__ import annotations

import csv
import hashlib
import io
from importlib import resources
from pathlib import Path

from .._io import json_text, write_text
from ..metrics import METRIC_NAMES, RESPONSE_METRIC_NAMES
from ..scenario import Scenario

__all__ = ["begin_study", "bundled_scenario", "metrics_table_csv", "metrics_table_md", "write_manifest", "sha256_file",
           "MANIFEST_FORMAT", "TABLE_COLUMNS", "RESPONSE_COLUMNS"]

TABLE_COLUMNS = ("controller",) + METRIC_NAMES
#: the companion tables of Tables 1 and 2 (table1_response, table2_response): docs/metrics.md
RESPONSE_COLUMNS = ("controller",) + RESPONSE_METRIC_NAMES


def bundled_scenario(name: str) -> Path:
    """Path of a scenario file shipped with the package (``paper``, ...)."""
    path = Path(str(resources.files("tiltri") / "scenarios" / f"{name}.toml"))
    if not path.exists():
        raise FileNotFoundError(f"no bundled scenario named {name!r}")
    return path


def metrics_table_csv(rows: list[dict], columns: tuple[str, ...] = TABLE_COLUMNS) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: (f"{v:.10g}" if isinstance(v := row.get(k), float) else v) for k in columns})
    return buf.getvalue()


def metrics_table_md(rows: list[dict], columns: tuple[str, ...] = TABLE_COLUMNS, title: str = "") -> str:
    units = {"ise_rad2s": "ISE [rad²·s]", "ise_deg2s": "ISE [deg²·s]", "iae": "IAE [rad·s]",
             "itae": "ITAE [rad·s²]", "energy": "energy [N²·m²·s]", "chattering": "chattering [N·m/s]",
             "e1_max_after_onset_deg": "max ‖e1‖ after onset [deg]", "saturated_fraction": "saturated [-]",
             "alloc_error_max_n_m": "max alloc. error [N·m]", "altitude_lost_m": "altitude lost [m]",
             "ise_law_deg2s": "ISE seen by the law [deg²·s]",
             "estimate_error_max_deg": "max attitude-estimate error [deg]",
             **{f"ise_{a}_deg2s": f"ISE {a} [deg²·s]" for a in ("roll", "pitch", "yaw")},
             **{f"overshoot_{a}_pct": f"overshoot {a} [%]" for a in ("roll", "pitch", "yaw", "max")},
             **{f"settling_{a}_s": f"2 % settling {a} [s]" for a in ("roll", "pitch", "yaw", "max")},
             "recovery_s": "recovery [s]"}
    head = [units.get(c, c) for c in columns]
    lines = ([f"{title}", ""] if title else []) + ["| " + " | ".join(head) + " |",
                                                    "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(f"{row[c]:.4g}" if isinstance(row[c], float) else str(row[c])
                                       for c in columns) + " |")
    return "\n".join(lines) + "\n"


# --- what a report reads (tiltri report, docs/report.md) ---------------------------------------------

MANIFEST_FORMAT = 1  #: version of the layout of a study's manifest.json


def sha256_file(path: str | Path) -> str:
    """SHA-256 of a file's bytes, as 64 hex digits."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def _entry(out: Path, path: str | Path) -> dict:
    path = Path(path)
    return {"path": path.relative_to(out).as_posix(), "sha256": sha256_file(path)}


def begin_study(out_dir: str | Path) -> Path:
    """The study's output folder, without a manifest: a study is complete only when its manifest
    is written, last, so one from an earlier run must not mark a run that is interrupted now."""
    out = Path(out_dir)
    (out / "manifest.json").unlink(missing_ok=True)
    return out


def write_manifest(out: str | Path, study: str, keys: tuple[str, ...], results: dict, scenarios: list[Scenario],
                   inputs: dict[str, str], tables: list[str], figures: list[Path], series: bool = True) -> Path:
    """Write each run's signals to ``series/`` and, last, ``manifest.json``: the study, tiltri's
    version, every input file (path and SHA-256 of the bytes read), the values of every scenario
    flown, and every file written (path relative to ``out``, SHA-256), runs with their series.

    Parameters
    ----------
    keys : names of the parts of a run's key, e.g. ("case", "controller").
    results : run key (a str, or a tuple of str as long as ``keys``) -> Result.
    tables : stems of the tables written (``table1`` for table1.csv and table1.md).
    series : False writes no series (the manifest then lists none).
    """
    from .._version import __version__

    out = Path(out)
    runs = []
    for key, res in results.items():
        parts = (key,) if isinstance(key, str) else tuple(key)
        run = {**dict(zip(keys, parts, strict=True)), "scenario": res.scenario, "status": res.status,
               "t_stop_s": float(res.t_stop), "samples": len(res.t)}
        if series:
            path = out / "series" / ("__".join(parts) + ".parquet")
            res.save(path, compact=True)
            run["series"] = _entry(out, path)
        runs.append(run)
    manifest = {
        "format": MANIFEST_FORMAT, "study": study, "tiltri": __version__,
        "inputs": [{"path": p, "sha256": h} for p, h in inputs.items()],
        "scenarios": {sc.name: sc.model_dump(mode="json") for sc in scenarios},
        "tables": [{"name": t, "csv": _entry(out, out / f"{t}.csv"), "md": _entry(out, out / f"{t}.md")}
                   for t in tables],
        "figures": [_entry(out, p) for p in figures],
        "keys": list(keys), "runs": runs,
    }
    path = out / "manifest.json"
    write_text(path, json_text(manifest, indent=1) + "\n")
    return path
