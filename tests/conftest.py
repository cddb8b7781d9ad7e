"""Shared fixtures: the paper scenario and its three runs."""

from __future__ import annotations

import multiprocessing
import shutil
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pytest

import tiltri
from helpers import PAPER, dask_cluster


@pytest.fixture(scope="session")
def paper() -> tiltri.Scenario:
    return tiltri.load_scenario(PAPER)


@pytest.fixture(scope="session")
def paper_runs(paper) -> dict[str, tiltri.Result]:
    return {name: tiltri.simulate(paper, name, record_weights=True) for name in tiltri.PAPER_CONTROLLERS}


@pytest.fixture(scope="session")
def dask_scheduler():
    """One real Dask cluster on loopback (a scheduler and 2 one-thread worker processes) for the
    session's Dask tests, started once: its address."""
    with dask_cluster(workers=2) as addr:
        yield addr


@pytest.fixture(scope="session")
def vehicle_study_run(tmp_path_factory):
    """``tiltri vehicle`` once per session: (out folder, results, rows) of Table 3."""
    from tiltri.studies import vehicle

    out = tmp_path_factory.mktemp("vehicle")
    results, rows = vehicle.run_vehicle(out)
    return out, results, rows


def _flight_study(out: Path):
    from tiltri.studies import flight

    results, rows = flight.run_flight(out, series=False, workers=1)  # the figures and table; no 20 MB series per run
    return out, results, rows


def _report_outputs(base: Path) -> dict:
    """Short runs of every kind of output under one folder, as ``make paper`` leaves out/: the
    paper's study on a 12 s scenario, case 1, one vehicle airframe, the paper plant with two
    sensings, a 3-sample campaign, a small contest and another folder of tables; and the report
    built from them (tests/test_report.py)."""
    import textwrap

    from tiltri import studies
    from tiltri.campaign import load_campaign, run_campaign
    from tiltri.contest import run_contest
    from tiltri.report import build_report
    from tiltri.tune import load_contest

    root = base / "out"
    root.mkdir(parents=True)
    short = root.parent / "short_paper.toml"
    short.write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = 12.0\n')
    paper_results, _ = studies.run_paper(short, root / "paper")
    studies.run_cases(root / "cases", cases=("case1",))
    studies.run_vehicle(root / "vehicle", airframes=("tilt_all",), conditions=("healthy", "tail_rotor_eta0.6"))
    studies.run_sensing(root / "sensing", plants=("paper",), conditions=("perfect", "mpu6000"))
    (root.parent / "short.toml").write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = 0.5\n')
    (root.parent / "campaign.toml").write_text(textwrap.dedent("""\
        name = "tiny"
        base = "short.toml"
        controllers = ["rastc", "smc"]
        samples = 3
        seed = 1
        chunk_size = 2

        [[parameter]]
        path = "actuator_fault.effectiveness[0]"
        distribution = "uniform"
        low = 0.5
        high = 1.0
        """))
    run_campaign(load_campaign(root.parent / "campaign.toml"), root / "campaign" / "tiny", workers=1, progress=False)
    (root.parent / "contest.toml").write_text(textwrap.dedent("""\
        name = "tiny"
        laws = ["rastc", "pid"]
        budget = 8
        effort_weights = [0.0]
        [[train]]
        scenario = "short.toml"
        [[test]]
        campaign = "campaign.toml"
        samples = 3
        [bounds.rastc]
        "control.attitude_gain_1_s[0]" = [5.0, 60.0]
        [bounds.pid]
        "control.pid.rate_p_1_s[0]" = [5.0, 80.0]
        """))
    run_contest(load_contest(root.parent / "contest.toml"), root / "contest", workers=1, progress=False)
    other = root / "other"  # any folder of tables, as another tool may write
    other.mkdir()
    (other / "leaderboard.csv").write_text("rank,controller,score\n1,rastc,0.25\n2,smc,1.5\n")
    (other / "leaderboard.md").write_text("Leaderboard: the tuned laws\n\n| rank | controller | score [-] |\n")
    (other / "tuned.json").write_text('{"rastc": {"k1": [20, 20, 10]}}\n')
    report = build_report(root)
    return {"root": root, "short": short, "paper_results": paper_results, "report": report,
            "html": report.path.read_text(encoding="utf-8")}


#: the tests that read Table 5 (the doc-number test through request.getfixturevalue)
_FLIGHT_READERS = ("test_every_quoted_number_is_the_program_s",)


def _start(config, key, fn, prefix: str) -> None:
    """fn(folder) at once in a process of its own (forked), its folder a fresh temporary one."""
    out = Path(tempfile.mkdtemp(prefix=prefix))
    pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("fork"))
    config.stash[key] = (pool, pool.submit(fn, out), out)


def pytest_collection_modifyitems(session, config, items):
    """When the session will read Table 5, or test the report, start that work at once in a process
    of its own: pytest runs on one core, and the study's 512 runs (the report's short studies) take
    the other while the tests before them run."""
    if any("flight_study_run" in item.fixturenames or item.name in _FLIGHT_READERS for item in items):
        _start(config, _FLIGHT, _flight_study, "tiltri-flight-")
    if any("report_outputs" in item.fixturenames for item in items):
        _start(config, _REPORT, _report_outputs, "tiltri-report-")


def pytest_unconfigure(config):
    for key in (_FLIGHT, _REPORT):
        started = config.stash.get(key, None)
        if started is None:
            continue
        pool, future, out = started
        if future.done():
            pool.shutdown(wait=True)
        else:  # the session ended before a test read it (-x, -k, Ctrl-C): stopped, not waited for
            from tiltri.campaign.engine import _stop_pool

            _stop_pool(pool)
        shutil.rmtree(out, ignore_errors=True)


_FLIGHT = pytest.StashKey[tuple]()
_REPORT = pytest.StashKey[tuple]()


@pytest.fixture(scope="session")
def report_outputs(request, tmp_path_factory):
    """_report_outputs' folder and report, from the process started at collection (or made here)."""
    started = request.config.stash.get(_REPORT, None)
    if started is not None:
        return started[1].result()
    return _report_outputs(tmp_path_factory.mktemp("report"))


@pytest.fixture(scope="session")
def flight_study_run(request, tmp_path_factory):
    """``tiltri flight`` once per session: (out folder, results of the figures' law, rows) of Table 5,
    from the process started at collection (or run here when none was)."""
    started = request.config.stash.get(_FLIGHT, None)
    if started is not None:
        return started[1].result()
    return _flight_study(tmp_path_factory.mktemp("flight"))


@pytest.fixture(scope="session")
def sensing_study_run(tmp_path_factory):
    """``tiltri sensing`` once per session: (out folder, results, rows) of Table 4."""
    from tiltri.studies import sensing

    out = tmp_path_factory.mktemp("sensing")
    results, rows = sensing.run_sensing(out)
    return out, results, rows
