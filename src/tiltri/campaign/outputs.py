"""What a campaign's results give: the whole table read back in order, ``summary.csv`` and the
plots (:mod:`tiltri.campaign.figures`)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..controllers import CORE_CONTROLLERS

__all__ = ["read_results", "summarize", "controller_order", "SUMMARY_COLUMNS"]


def controller_order(names) -> list[str]:
    """The controllers of a campaign's rows in the order its tables use: the core's laws in
    registry order, then the user laws in the order they first appear."""
    seen = list(dict.fromkeys(names))
    return [c for c in CORE_CONTROLLERS if c in seen] + [c for c in seen if c not in CORE_CONTROLLERS]


def read_results(out: str | Path):
    """The whole campaign as one pyarrow Table, sorted by sample then controller order."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    files = sorted((Path(out) / "results").glob("chunk-*.parquet"))
    if not files:
        raise FileNotFoundError(f"{out}: no results")
    table = pa.concat_tables([pq.read_table(f) for f in files])
    order = {c: i for i, c in enumerate(controller_order(table.column("controller").to_pylist()))}
    rank = np.array([order[c] for c in table.column("controller").to_pylist()])
    idx = np.lexsort((rank, table.column("sample").to_numpy()))
    return table.take(pa.array(idx))


#: summary.csv's columns; the ISE statistics in deg^2 s, as the study tables give ISE (Tables 2-4), from
#: the rows' ``ise_deg2s`` (the rows also keep ``ise_rad2s``, Table 1's unit)
SUMMARY_COLUMNS = ("controller", "runs", "success_rate", "ise_median_deg2s", "ise_p95_deg2s", "ise_worst_deg2s",
                   "chattering_median")


def summarize(table) -> str:
    """summary.csv: per controller, success rate and ISE statistics [deg^2 s] over the completed runs."""
    from ..studies import metrics_table_csv

    rows = []
    controllers = table.column("controller").to_numpy(zero_copy_only=False)
    status = table.column("status").to_numpy(zero_copy_only=False)
    ise_all = table.column("ise_deg2s").to_numpy()
    chat_all = table.column("chattering").to_numpy()
    for name in controller_order(controllers):
        mine = controllers == name
        ok = mine & (status == "completed")
        ise, chat = ise_all[ok], chat_all[ok]
        stat = (lambda f, x: float(f(x)) if len(x) else float("nan"))
        rows.append({"controller": name, "runs": int(mine.sum()), "success_rate": float(ok.sum() / mine.sum()),
                     "ise_median_deg2s": stat(np.median, ise),
                     "ise_p95_deg2s": stat(lambda x: np.percentile(x, 95), ise),
                     "ise_worst_deg2s": stat(np.max, ise), "chattering_median": stat(np.median, chat)})
    return metrics_table_csv(rows, SUMMARY_COLUMNS)


def _plots(table, out: Path) -> None:
    from . import figures

    figures.save(figures.campaign_cdf_figure(table), out, "ise_cdf")
    figures.save(figures.campaign_min_effectiveness_figure(table), out, "ise_vs_min_effectiveness")
