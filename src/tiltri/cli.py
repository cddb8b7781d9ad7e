"""The ``tiltri`` command line.

Exit codes: 0 done, 2 bad input (the message names the problem), 3 a
simulation diverged (the message gives the time and the state), 130 / 143 a
campaign stopped by Ctrl-C / SIGTERM (the message says how to resume it).
Warnings (settings accepted but probably not meant) go to stderr as
``warning: FILE: FIELD = VALUE: ...`` lines.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import warnings
from pathlib import Path

from rich.console import Console
from rich.markup import escape
from rich.table import Table

from ._io import json_text
from .controllers import CORE_CONTROLLERS, SPEC_FORMS, ControllerError
from .export import SUFFIX_TEXT, SUFFIXES
from .metrics import METRIC_NAMES
from .scenario import ScenarioError, ScenarioWarning, check_precision, load_scenario

EXIT_OK, EXIT_BAD_INPUT, EXIT_DIVERGED = 0, 2, 3
EXIT_INTERRUPTED = 130  #: 128 + SIGINT, as a shell reports Ctrl-C
EXIT_IO = 74  #: EX_IOERR (sysexits.h): an output could not be written (a full disk, a lost mount)


def _nearest_existing(path: Path) -> Path:
    path = path.absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _unwritable(path: Path, kind: str) -> str | None:
    """Why an output path cannot be written (None: it can), tried by making and removing a
    temporary entry where the output will go, without leaving anything behind."""
    import tempfile

    if kind == "folder" and path.exists() and not path.is_dir():
        return "names a file, not a folder"
    if kind == "file" and path.is_dir():
        return "names a folder, not a file"
    where = path if kind == "folder" and path.is_dir() else _nearest_existing(path if kind == "folder" else path.parent)
    if not where.is_dir():
        return f"cannot be written: {where} is not a folder"
    try:
        probe = tempfile.mkdtemp(prefix=".tiltri-probe-", dir=where)
        os.rmdir(probe)
    except OSError as exc:
        return f"cannot be written ({exc.strerror or exc})"
    return None


def _check_outputs(args) -> None:
    """Every output of the command can be written: checked before any simulation starts."""
    for option, attr, kind in (("--out", "out", "folder"), ("--out", "out_file", "file"), ("--save", "save", "file"),
                               ("--output", "output", "file")):
        path = getattr(args, attr, None)
        if path is not None:
            why = _unwritable(Path(path), kind)
            if why is not None:
                raise ScenarioError(f"tiltri {args.command}", option, str(path), why)


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, not {text!r}")
    return value


def _save_path(text: str) -> Path:
    path = Path(text)
    if path.suffix.lower() not in SUFFIXES:
        raise argparse.ArgumentTypeError(f"{text!r}: the suffix chooses the format: {SUFFIX_TEXT}")
    return path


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


def _print_response(m) -> None:
    """The per-axis indices of one run, one row per axis, and the recovery after each fault onset."""
    table = Table(title="per axis, over the set-point changes (docs/metrics.md)")
    for col in ("axis", "ISE [deg²·s]", "overshoot [%]", "2 % settling [s]"):
        table.add_column(escape(col), justify="left" if col == "axis" else "right")
    for axis in ("roll", "pitch", "yaw"):
        table.add_row(axis, *(f"{getattr(m, f'{n}_{axis}_{u}'):.5g}"
                              for n, u in (("ise", "deg2s"), ("overshoot", "pct"), ("settling", "s"))))
    table.add_row("all", f"{m.ise_deg2s:.5g}", f"{m.overshoot_max_pct:.5g}", f"{m.settling_max_s:.5g}")
    console = Console()
    if not console.is_terminal:
        console = Console(width=120)
    console.print(table)
    if m.fault_onsets_s:
        print("recovery after each fault onset: " + ", ".join(
            f"{t:g} s: {r:.4g} s" for t, r in zip(m.fault_onsets_s, m.recovery_times_s, strict=True)))


def _series_written(args) -> str:
    """The end of a study's "wrote" line: the series only when they were written."""
    return ", series/ and manifest.json" if args.series else " and manifest.json"


def _cmd_paper(args) -> int:
    from .studies.paper import run_paper

    results, rows = run_paper(args.scenario, args.out, series=args.series)
    _print_table(rows, "Table 1: ISE and effort of the three controllers (paper scenario)")
    print(f"wrote {args.out}/table1.csv, table1.md, table1_response.csv, table1_response.md, figures fig03-fig09 "
          f"(PNG, PDF){_series_written(args)}")
    bad = [r for r in results.values() if r.status != "completed"]
    for r in bad:
        print(f"error: {r.controller} diverged: {r.diverged_message}", file=sys.stderr)
    return EXIT_DIVERGED if bad else EXIT_OK


def _cmd_cases(args) -> int:
    from .studies.cases import run_cases

    results, rows = run_cases(args.out, series=args.series)
    _print_table(rows, "Table 2: the three controllers under cases 1-3", key="case")
    print(f"wrote {args.out}/table2.csv, table2.md, table2_response.csv, table2_response.md, figures fig10-fig13 "
          f"(PNG, PDF){_series_written(args)}")
    bad = [(k, r) for k, r in results.items() if r.status != "completed"]
    for (case, name), r in bad:
        print(f"error: {case}/{name} diverged: {r.diverged_message}", file=sys.stderr)
    return EXIT_DIVERGED if bad else EXIT_OK


def _print_study(results: dict, rows: list[dict], columns: tuple[str, ...], keys: tuple[str, ...], title: str,
                 wrote: str) -> int:
    """A study's table, what it wrote, and a note on stderr per diverged run. Diverged runs are
    results (a row with status "diverged"), so the command still exits 0."""
    table = Table(title=title)
    for col in columns:
        table.add_column(col, justify="left" if col in keys else "right")
    for row in rows:
        table.add_row(*[str(row[k]) if not isinstance(row[k], float) else f"{row[k]:.5g}" for k in columns])
    console = Console()
    if not console.is_terminal:
        console = Console(width=230)  # logs and pipes: never truncate the numbers or the names
    console.print(table)
    print(wrote)
    for key, r in results.items():
        if r.status != "completed":
            print(f"note: {'/'.join(key)} {r.status}: {r.diverged_message}", file=sys.stderr)
    return EXIT_OK


#: the studies with one table of many runs: command -> (module, runner, columns, key columns, title, files)
_STUDIES = {
    "vehicle": ("vehicle", "run_vehicle", "VEHICLE_COLUMNS", ("airframe", "controller", "condition", "status"),
                "Table 3: the three controllers on the rotor-level vehicle, faults from {VEHICLE_ONSET_S:g} s",
                "table3.csv, table3.md, figures fig14-fig20"),
    "sensing": ("sensing", "run_sensing", "SENSING_COLUMNS", ("plant", "controller", "sensing", "status"),
                "Table 4: the three controllers with simulated sensors and the attitude estimator",
                "table4.csv, table4.md, figures fig21-fig22"),
    "flight": ("flight", "run_flight", "FLIGHT_COLUMNS", ("airframe", "law", "condition", "allocation", "navigation",
                                                          "status", "lost_axes"),
               "Table 5: every law in the position flight stack, faults from {FLIGHT_ONSET_S:g} s, passive and "
               "active allocation, on the true state and on the navigation filter",
               "table5.csv, table5.md, figures fig23-fig27"),
}


def _cmd_study(args) -> int:
    """Table 3, 4 or 5: a study of many runs, one row each."""
    import importlib

    module, runner, columns, keys, title, files = _STUDIES[args.command]
    mod = importlib.import_module(f".studies.{module}", __package__)
    results, rows = getattr(mod, runner)(args.out, series=args.series)
    return _print_study(results, rows, getattr(mod, columns), keys, title.format(**vars(mod)),
                        f"wrote {args.out}/{files} (PNG, PDF){_series_written(args)}")


class _Terminated(KeyboardInterrupt):
    """SIGTERM, stopping a campaign as Ctrl-C does."""


def _terminate(signum, frame):
    raise _Terminated()


def _resume_command(args, command: str, options: tuple[str, ...]) -> str:
    """The command line that runs (and so resumes) the job of ``args``."""
    import os
    import shlex

    spec = getattr(sys.modules.get("__main__"), "__spec__", None)
    if spec is not None and spec.name not in (None, "__main__"):
        prog = [sys.executable, "-m", spec.name]
    else:
        prog = [sys.argv[0] if os.path.basename(sys.argv[0]).startswith("tiltri") else "tiltri"]
    words = [*prog, command, str(args.file)]
    for option in options:
        value = getattr(args, option)
        if value is not None:
            words += [f"--{option}", str(value)]
    return shlex.join(words)


def _campaign_command(args) -> str:
    return _resume_command(args, "campaign", ("out", "workers", "scheduler", "samples"))


def _interruptible(job, stopped) -> int | None:
    """Run ``job()``; Ctrl-C (exit 130) or SIGTERM (exit 143) stops it and its workers at once, and
    ``stopped()`` returns the one line to print (what is saved, the command that resumes).
    Returns the exit code of an interrupt, or None when ``job`` finished."""
    import signal
    import threading

    handlers = threading.current_thread() is threading.main_thread()  # only there can they be set
    previous = (signal.getsignal(signal.SIGINT), signal.signal(signal.SIGTERM, _terminate)) if handlers else None
    try:
        job()
    except KeyboardInterrupt as stop:
        if handlers:
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C now would only print a traceback
        print(f"interrupted: {stopped()}", file=sys.stderr, flush=True)
        return 143 if isinstance(stop, _Terminated) else 130
    finally:
        for signum, handler in zip((signal.SIGINT, signal.SIGTERM), previous or ()):
            if handler is not None:  # None: set outside Python, cannot be restored from here
                signal.signal(signum, handler)
    return None


def _cmd_campaign(args) -> int:
    """Run a campaign. Ctrl-C (exit 130) or SIGTERM (exit 143) stops it and its workers at once
    and prints one line: the samples saved and the command that resumes."""
    from .campaign import load_campaign, run_campaign, saved_samples

    plan = out = None

    def job():
        nonlocal plan, out
        plan = load_campaign(args.file, samples=args.samples)
        out = args.out or Path("out/campaign") / plan.campaign.name
        run_campaign(plan, out, workers=args.workers, scheduler=args.scheduler)

    def stopped():
        saved = "no sample run yet" if out is None else \
            f"{saved_samples(plan, out)} of {plan.campaign.samples} samples saved in {out}/results"
        return f"{saved}; resume with: {_campaign_command(args)}"

    code = _interruptible(job, stopped)
    if code is not None:
        return code
    print((out / "summary.csv").read_text(), end="")
    print(f"wrote {out}/results (Parquet), summary.csv, ise_cdf and ise_vs_min_effectiveness (PNG, PDF)")
    return EXIT_OK


def _tuning_saved(out) -> str:
    from .tune import STATE_FILE, TUNED_FILE

    if out is None:
        return "nothing run yet"
    if (Path(out) / TUNED_FILE).exists():
        return f"the tuning is finished ({out}/{TUNED_FILE})"
    if (Path(out) / STATE_FILE).exists():
        import pickle

        tunings = pickle.loads((Path(out) / STATE_FILE).read_bytes())["tunings"]
        return f"{sum(t.generations for t in tunings)} generations saved in {out}/{STATE_FILE}"
    return "no generation finished yet"


def _contest_job(args, run, out: list):
    """The job of `tiltri tune` and `tiltri contest`: load the file, then ``run(contest, OUT, ...)``;
    OUT is appended to ``out`` once known, for the line an interrupt prints."""
    def job():
        from .tune import load_contest

        contest = load_contest(args.file)
        out.append(Path(args.out or Path("out/contest") / contest.spec.name))
        run(contest, out[0], workers=args.workers, scheduler=args.scheduler)

    return job


def _cmd_tune(args) -> int:
    """Tune every law of a contest file; resumable as a campaign is."""
    from .tune import tune

    out: list[Path] = []
    code = _interruptible(_contest_job(args, tune, out), lambda: f"{_tuning_saved(out[0] if out else None)}; "
                          f"resume with: {_resume_command(args, 'tune', ('out', 'workers', 'scheduler'))}")
    if code is not None:
        return code
    out = out[0]
    tuned = json.loads((out / "tuned.json").read_text())
    rows = [{"law": t["law"], "effort_weight": t["effort_weight"], "objective": t["objective"],
             "evaluations": t["evaluations"], **(t["gains"] or {})} for t in tuned["tunings"]]
    for r in rows:
        print(", ".join(f"{k}={v:.5g}" if isinstance(v, float) else f"{k}={v}" for k, v in r.items()))
    print(f"wrote {out}/tuned.json")
    return EXIT_OK


def _cmd_contest(args) -> int:
    """Tune (or reuse the tuning), then compare every law on the held-out test set."""
    from .contest import run_contest

    out: list[Path] = []

    def stopped():
        done = len(list((out[0] / "results").glob("chunk-*.parquet"))) if out else 0
        return f"{_tuning_saved(out[0] if out else None)}, {done} test chunks saved; resume with: " \
               f"{_resume_command(args, 'contest', ('out', 'workers', 'scheduler'))}"

    code = _interruptible(_contest_job(args, run_contest, out), stopped)
    if code is not None:
        return code
    out = out[0]
    print((out / "leaderboard.md").read_text(), end="")
    print(f"wrote {out}/tuned.json, leaderboard.csv/.md, results (Parquet), fig_contest_front, fig_contest_box, "
          "fig_contest_cdf (PNG, PDF)")
    return EXIT_OK


def _cmd_report(args) -> int:
    """One self-contained HTML page of the outputs under a folder (docs/report.md)."""
    from .report import ReportError, build_report

    try:
        rep = build_report(args.dir, args.output)
    except ReportError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(f"wrote {rep.path} ({rep.counts}, {rep.bytes / 1e6:.1f} MB)")
    return EXIT_OK


def _cmd_params(args) -> int:
    """A PX4 or ArduPilot parameter file as the [control.pid] block (docs/firmware_params.md)."""
    from ._io import write_text
    from .firmware_params import convert

    conv = convert(args.file, args.scenario, args.torque_scale, args.out_file)
    if conv.unmapped:
        print(f"warning: {args.file}: no counterpart in the pid law, not used: {', '.join(conv.unmapped)}",
              file=sys.stderr)
    if args.out_file is None:
        print(conv.text, end="")
    else:
        write_text(args.out_file, conv.text)
        print(f"wrote {args.out_file}")
    return EXIT_OK


def _finite_or_none(metrics: dict) -> dict:
    """NaN as null (JSON has no NaN), in the per-onset lists too."""
    def clean(v):
        return [clean(x) for x in v] if isinstance(v, (list, tuple)) else (v if v == v else None)

    return {k: clean(v) for k, v in metrics.items()}


def _json_error(exc: ScenarioError | None, message: str, scenario=None, controller=None) -> str:
    if isinstance(exc, ControllerError):  # a bad --controller is a usage error: no file, no scenario field
        exc = None
    file = exc.source if exc and not exc.source.startswith("tiltri ") else None  # an option, not a file
    error = {"file": file, "field": exc.field if exc else None, "message": message}
    return json.dumps({"status": "error", "scenario": scenario, "controller": controller, "metrics": None,
                       "error": error})


def _cmd_run(args) -> int:
    from .simulate import simulate

    try:
        scenario = load_scenario(args.scenario)
        check_precision(scenario, args.precision)
        try:
            res = simulate(scenario, args.controller, precision=args.precision)
        except ControllerError as exc:  # named as the option it came from
            raise ControllerError("tiltri run", "--controller", exc.value, exc.allowed) from None
        except Exception as exc:  # a user law's step that raised or broke the protocol: one line, bad input
            if args.controller in CORE_CONTROLLERS:
                raise
            where = next((n for n in getattr(exc, "__notes__", ()) if n.startswith("raised in the step")), "")
            what = str(exc) if str(exc).startswith("returned ") else f"raised {type(exc).__name__}: {exc}"
            at = f" ({where.removeprefix('raised ')})" if where else ""
            raise ControllerError("tiltri run", "--controller", args.controller,
                                  f"the user law's step {what}{at}") from None
    except ScenarioError as exc:
        if args.json:
            print(_json_error(exc, str(exc), str(args.scenario), args.controller))
            exc.json_printed = True
        raise
    record = {"status": res.status, "scenario": str(args.scenario), "controller": args.controller,
              "precision": args.precision,
              "metrics": _finite_or_none(res.metrics.as_dict()) if res.status == "completed" else None}
    if res.status != "completed":
        record.update(reason=res.reason, t_stop=res.t_stop, nonfinite=list(res.nonfinite),
                      message=res.diverged_message)
    vm = res.vehicle_metrics
    if vm is not None:  # the rotor-level vehicle
        record["vehicle_metrics"] = _finite_or_none(vm.as_dict()) if res.status == "completed" else None
    if args.save is not None:
        try:
            res.save(args.save)
        except OSError as exc:  # checked writable at the start: the disk filled, a mount went away
            message = f"tiltri run: --save {args.save}: cannot be written ({exc.strerror or exc}); nothing was saved"
            print(f"error: {message}", file=sys.stderr)
            if args.json:
                record.update(status="error", error={"file": str(args.save), "field": "--save", "message": message})
                print(json_text(record))
            return EXIT_IO
        record["saved"] = str(args.save)
    if args.json:
        print(json_text(record))
    else:
        if args.save is not None:
            print(f"wrote {args.save}")
        _print_table([{"controller": args.controller, **res.metrics.as_dict()}],
                     f"{scenario.name}: {args.controller} ({res.status})")
        _print_response(res.metrics)
        if vm is not None and res.status == "completed":
            print(f"vehicle: saturated {vm.saturated_fraction:.3g} of the samples, largest allocation error "
                  f"{vm.alloc_error_max_n_m:.3g} N m, altitude lost {vm.altitude_lost_m:.3g} m, "
                  f"{'crashed' if vm.crashed else 'no crash'}")
    if res.status != "completed":
        print(f"error: {args.scenario}: {args.controller} diverged: {res.diverged_message}", file=sys.stderr)
        return EXIT_DIVERGED
    return EXIT_OK


class _UsageError(Exception):
    def __init__(self, parser: argparse.ArgumentParser, message: str):
        super().__init__(message)
        self.parser = parser


class _Parser(argparse.ArgumentParser):
    """argparse that raises on bad usage, so that main() answers in JSON when asked to."""

    def error(self, message: str):
        raise _UsageError(self, message)


def build_parser() -> argparse.ArgumentParser:
    from ._version import __version__

    p = _Parser(prog="tiltri", description="Fault-tolerant attitude control of tilt tri-rotor UAVs.")
    p.add_argument("--version", action="version", version=f"tiltri {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    pp = sub.add_parser("paper", help="the paper's study: Table 1 and Figs 3-9")
    pp.add_argument("--scenario", type=Path, default=None, help="scenario file (default: the bundled paper.toml)")
    pp.add_argument("--out", type=Path, default=Path("out/paper"), help="output folder (default: out/paper)")
    pp.set_defaults(func=_cmd_paper)

    pc = sub.add_parser("cases", help="the robustness cases: Table 2 and Figs 10-13")
    pc.add_argument("--out", type=Path, default=Path("out/cases"), help="output folder (default: out/cases)")
    pc.set_defaults(func=_cmd_cases)

    studies = [pp, pc]
    for name, text in (("vehicle", "the paper's study on the rotor-level vehicle: Table 3 and Figs 14-20"),
                       ("sensing", "the laws with simulated sensors and the estimator: Table 4 and Figs 21-22"),
                       ("flight", "every law in the position flight stack, passive and active fault tolerance: "
                                  "Table 5 and Figs 23-27")):
        studies.append(ps := sub.add_parser(name, help=text))
        ps.add_argument("--out", type=Path, default=Path(f"out/{name}"), help=f"output folder (default: out/{name})")
        ps.set_defaults(func=_cmd_study)
    for study_parser in studies:
        study_parser.add_argument("--no-series", dest="series", action="store_false",
                                  help="write no series/*.parquet (every run's signals; the report then shows the "
                                       "tables only)")

    pm = sub.add_parser("campaign", help="Monte Carlo campaign over a fault and disturbance envelope")
    pm.add_argument("file", type=Path, help="campaign file (see scenarios/campaign_envelope.toml)")
    pm.add_argument("--out", type=Path, default=None, help="output folder (default: out/campaign/NAME)")
    pm.add_argument("--workers", type=_positive_int, default=None, help="local worker processes (default: every core)")
    pm.add_argument("--scheduler", default=None, help="run on a Dask cluster, e.g. tcp://HOST:8786")
    pm.add_argument("--samples", type=_positive_int, default=None, help="override the file's sample count")
    pm.set_defaults(func=_cmd_campaign)

    for name, func, text in (("tune", _cmd_tune, "tune every law of a contest file with the same budget (CMA-ES)"),
                             ("contest", _cmd_contest, "tune, then compare every law on held-out scenarios")):
        pt = sub.add_parser(name, help=text)
        pt.add_argument("file", type=Path, help="contest file (see scenarios/contest_paper.toml, docs/contest.md)")
        pt.add_argument("--out", type=Path, default=None, help="output folder (default: out/contest/NAME)")
        pt.add_argument("--workers", type=_positive_int, default=None,
                        help="local worker processes (default: every core)")
        pt.add_argument("--scheduler", default=None, help="run on a Dask cluster, e.g. tcp://HOST:8786")
        pt.set_defaults(func=func)

    pt = sub.add_parser("report", help="one self-contained HTML page of the outputs of studies, campaigns, contests")
    pt.add_argument("dir", type=Path, help="an output folder (out/paper, ...) or a folder above several (out)")
    pt.add_argument("--output", type=Path, default=None, help="the HTML file (default: DIR/report.html)")
    pt.set_defaults(func=_cmd_report)

    from .firmware_params import torque_scale_arg

    pf = sub.add_parser("params", help="a PX4 or ArduPilot parameter file as the [control.pid] block of a scenario")
    pf.add_argument("file", type=Path, help="QGroundControl .params or ArduPilot .param file")
    pf.add_argument("--scenario", type=Path, default=None,
                    help="scenario giving the inertia and the airframe (default: the bundled vehicle_base.toml)")
    pf.add_argument("--torque-scale", type=torque_scale_arg, default=None, metavar="R,P,Y",
                    help="N m per unit torque of the firmware, per axis (default: the airframe's largest torque)")
    pf.add_argument("--out", dest="out_file", type=Path, default=None, metavar="FILE.toml",
                    help="write the scenario file here (default: print it)")
    pf.set_defaults(func=_cmd_params)

    pr = sub.add_parser("run", help="one controller on one scenario; prints the metrics")
    pr.add_argument("scenario", type=Path)
    pr.add_argument("--controller", default="rastc", metavar="LAW",
                    help=f"a law of the core ({', '.join(CORE_CONTROLLERS)}; default rastc) or a user law: "
                         f"{SPEC_FORMS.replace('%', '%%')}")
    pr.add_argument("--precision", choices=("float64", "float32"), default="float64",
                    help="arithmetic of the controller (the plant is always double)")
    pr.add_argument("--json", action="store_true", help="print one JSON object")
    pr.add_argument("--save", type=_save_path, default=None,
                    help=f"write every logged signal, with units and metadata, to FILE ({SUFFIX_TEXT})")
    pr.set_defaults(func=_cmd_run)
    return p


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    if issubclass(category, ScenarioWarning):
        print(f"warning: {message}", file=sys.stderr)
    else:
        _default_showwarning(message, category, filename, lineno, file, line)


_default_showwarning = warnings.showwarning


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    warnings.showwarning = _show_warning
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        exc.parser.print_usage(sys.stderr)
        print(f"{exc.parser.prog}: error: {exc}", file=sys.stderr)
        if "--json" in argv:
            print(_json_error(None, str(exc)))
        return EXIT_BAD_INPUT
    except SystemExit as exc:  # --help
        return int(exc.code or 0)
    try:
        _check_outputs(args)
        return args.func(args)
    except KeyboardInterrupt:  # Ctrl-C: a study is complete only once its manifest is written
        print(f"interrupted: tiltri {args.command} stopped before it finished", file=sys.stderr)
        return EXIT_INTERRUPTED
    except OSError as exc:  # a full disk, a lost mount: every file is written whole or not at all
        what = f"cannot write {exc.filename}" if exc.filename else "an output could not be written"
        again = "; run the same command again to resume" if args.command in ("campaign", "tune", "contest") else ""
        print(f"error: tiltri {args.command}: {what} ({exc.strerror or exc}); no file is left half-written{again}",
              file=sys.stderr)
        if getattr(args, "json", False):
            print(json_text({"status": "error", "error": {"file": exc.filename, "field": None,
                                                          "message": f"{what} ({exc.strerror or exc})"}}))
        return EXIT_IO
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        if getattr(args, "json", False) and not getattr(exc, "json_printed", False):
            print(_json_error(exc, str(exc), str(getattr(args, "scenario", "")) or None,
                              getattr(args, "controller", None)))
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())


def _entry() -> None:
    sys.exit(main())
