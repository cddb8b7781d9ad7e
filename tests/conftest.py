"""Shared fixtures: the paper scenario and its three runs."""

from __future__ import annotations

import pytest

import tiltri
from helpers import PAPER


@pytest.fixture(scope="session")
def paper() -> tiltri.Scenario:
    return tiltri.load_scenario(PAPER)


@pytest.fixture(scope="session")
def paper_runs(paper) -> dict[str, tiltri.Result]:
    return {name: tiltri.simulate(paper, name, record_weights=True) for name in tiltri.PAPER_CONTROLLERS}
