"""The ``tiltri`` command line.

Exit codes: 0 done, 2 bad input (the message names the problem), 3 a
simulation diverged (the message gives the time and the state).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from rich.console import Console
from rich.table import Table

from .controllers import CORE_CONTROLLERS
from .metrics import METRIC_NAMES
from .scenario import ScenarioError, load_scenario

EXIT_OK, EXIT_BAD_INPUT, EXIT_DIVERGED = 0, 2, 3


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, not {text!r}")
    return value


def _print_table(rows: list[dict], title: str, key: str = "controller") -> None:
    keys = (key, "controller") if key != "controller" else (key,)
    table = Table(title=title)
    for col in (*keys, *METRIC_NAMES):
        table.add_column(col, justify="left" if col in keys else "right")
    for row in rows:
        table.add_row(*[str(row[k]) for k in keys] + [f"{row[m]:.5g}" for m in METRIC_NAMES])
    console = Console()
    if not console.is_terminal:
        console = Console(width=120)  # logs and pipes: never truncate the numbers
    console.print(table)


def _cmd_paper(args) -> int:
    from .study import run_paper

    results, rows = run_paper(args.scenario, args.out)
    _print_table(rows, "Table 1: ISE and effort of the three controllers (paper scenario)")
    print(f"wrote {args.out}/table1.csv, table1.md and figures fig03-fig09 (PNG, PDF)")
    bad = [r for r in results.values() if r.status != "completed"]
    for r in bad:
        print(f"error: {r.controller} diverged: {r.diverged_message}", file=sys.stderr)
    return EXIT_DIVERGED if bad else EXIT_OK


def _cmd_cases(args) -> int:
    from .study import run_cases

    results, rows = run_cases(args.out)
    _print_table(rows, "Table 2: the three controllers under cases 1-3", key="case")
    print(f"wrote {args.out}/table2.csv, table2.md and figures fig10-fig12 (PNG, PDF)")
    bad = [(k, r) for k, r in results.items() if r.status != "completed"]
    for (case, name), r in bad:
        print(f"error: {case}/{name} diverged: {r.diverged_message}", file=sys.stderr)
    return EXIT_DIVERGED if bad else EXIT_OK


def _cmd_campaign(args) -> int:
    from .campaign import load_campaign, run_campaign

    plan = load_campaign(args.file, samples=args.samples)
    out = args.out or Path("out/campaign") / plan.campaign.name
    run_campaign(plan, out, workers=args.workers, scheduler=args.scheduler)
    print((out / "summary.csv").read_text(), end="")
    print(f"wrote {out}/results (Parquet), summary.csv, ise_cdf and ise_vs_min_effectiveness (PNG, PDF)")
    return EXIT_OK


def _cmd_run(args) -> int:
    from .simulate import simulate

    scenario = load_scenario(args.scenario)
    res = simulate(scenario, args.controller, precision=args.precision)
    # JSON has no NaN: the indices of a diverged run are null
    record = {k: (v if v == v else None) for k, v in res.metrics.as_dict().items()} | {"status": res.status}
    if res.status != "completed":
        record.update(reason=res.reason, t_stop=res.t_stop)
    if args.json:
        print(json.dumps(record))
    else:
        _print_table([{"controller": args.controller, **res.metrics.as_dict()}],
                     f"{scenario.name}: {args.controller} ({res.status})")
    if res.status != "completed":
        print(f"error: {args.scenario}: {args.controller} diverged: {res.diverged_message}", file=sys.stderr)
        return EXIT_DIVERGED
    return EXIT_OK


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="tiltri", description="Fault-tolerant attitude control of tilt tri-rotor UAVs.")
    sub = p.add_subparsers(dest="command", required=True)

    pp = sub.add_parser("paper", help="the paper's study: Table 1 and Figs 3-9")
    pp.add_argument("--scenario", type=Path, default=None, help="scenario file (default: the bundled paper.toml)")
    pp.add_argument("--out", type=Path, default=Path("out/paper"), help="output folder (default: out/paper)")
    pp.set_defaults(func=_cmd_paper)

    pc = sub.add_parser("cases", help="the robustness cases: Table 2 and Figs 10-12")
    pc.add_argument("--out", type=Path, default=Path("out/cases"), help="output folder (default: out/cases)")
    pc.set_defaults(func=_cmd_cases)

    pm = sub.add_parser("campaign", help="Monte Carlo campaign over a fault and disturbance envelope")
    pm.add_argument("file", type=Path, help="campaign file (see scenarios/campaign_envelope.toml)")
    pm.add_argument("--out", type=Path, default=None, help="output folder (default: out/campaign/NAME)")
    pm.add_argument("--workers", type=_positive_int, default=None, help="local worker processes (default: every core)")
    pm.add_argument("--scheduler", default=None, help="run on a Dask cluster, e.g. tcp://HOST:8786")
    pm.add_argument("--samples", type=_positive_int, default=None, help="override the file's sample count")
    pm.set_defaults(func=_cmd_campaign)

    pr = sub.add_parser("run", help="one controller on one scenario; prints the metrics")
    pr.add_argument("scenario", type=Path)
    pr.add_argument("--controller", choices=CORE_CONTROLLERS, default="rastc")
    pr.add_argument("--precision", choices=("float64", "float32"), default="float64",
                    help="arithmetic of the controller (the plant is always double)")
    pr.add_argument("--json", action="store_true", help="print one JSON object")
    pr.set_defaults(func=_cmd_run)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse exits 2 on bad usage, 0 on --help
        return int(exc.code or 0)
    try:
        return args.func(args)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())


def _entry() -> None:
    sys.exit(main())
