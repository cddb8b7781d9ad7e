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


#: the tests that read Table 5 (the doc-number test through request.getfixturevalue)
_FLIGHT_READERS = ("test_every_quoted_number_is_the_program_s",)


def pytest_collection_modifyitems(session, config, items):
    """When the session will read Table 5, start the study at once in a process of its own: pytest runs
    on one core, and the study's 512 runs take the other while the tests before it run."""
    if not any("flight_study_run" in item.fixturenames or item.name in _FLIGHT_READERS for item in items):
        return
    out = Path(tempfile.mkdtemp(prefix="tiltri-flight-"))
    pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("fork"))
    config.stash[_FLIGHT] = (pool, pool.submit(_flight_study, out), out)


def pytest_unconfigure(config):
    started = config.stash.get(_FLIGHT, None)
    if started is not None:
        pool, future, out = started
        if future.done():
            pool.shutdown(wait=True)
        else:  # the session ended before a test read it (-x, -k, Ctrl-C): stopped, not waited for
            from tiltri.campaign.engine import _stop_pool

            _stop_pool(pool)
        shutil.rmtree(out, ignore_errors=True)


_FLIGHT = pytest.StashKey[tuple]()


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
