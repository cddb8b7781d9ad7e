"""The laws beyond the paper (pid, stsmc, astsmc, indi) through the registry: they fly the paper
scenario in both precisions, appear everywhere a law is named, and a value their core check
refuses names its scenario field. Their own properties are tested in core/tests."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import tiltri
from tiltri import ScenarioError

from helpers import PAPER

NEW = ("pid", "stsmc", "astsmc", "indi")


def test_the_registry_adds_five_laws_to_the_papers_three():
    assert tiltri.PAPER_CONTROLLERS == ("rastc", "rastc_nocuc", "smc")
    assert tiltri.CORE_CONTROLLERS == tiltri.PAPER_CONTROLLERS + NEW + ("geometric",)


@pytest.mark.parametrize("law", NEW)
def test_each_new_law_flies_the_paper_scenario_in_both_precisions(paper, law):
    f64 = tiltri.simulate(paper, law)
    f32 = tiltri.simulate(paper, law, precision="float32")
    assert f64.status == f32.status == "completed"
    assert f64.metrics.ise_deg2s < 20.0  # hand-set defaults: within 3x of RASTC's 7.03
    assert f32.metrics.ise_deg2s == pytest.approx(f64.metrics.ise_deg2s, rel=1e-3)
    assert np.max(np.abs(f32.u - f64.u)) > 0  # really single precision
    settled = ((f64.t >= 5) & (f64.t <= 10)) | (f64.t >= 15)
    assert np.rad2deg(np.max(np.abs(f64.e1[settled]))) < 1.0


@pytest.mark.parametrize("law,block,key,member", [
    ("stsmc", "stsmc", "k1", "k1"), ("astsmc", "astsmc", "gain_floor", "alpha_m"),
    ("indi", "indi", "filter_cutoff_hz", "cutoff_hz"), ("pid", "pid", "d_cutoff_hz", "d_cutoff_hz"),
    ("geometric", "geometric", "k_r_n_m_rad", "k_R")])
def test_a_value_the_core_refuses_names_its_scenario_field(paper, law, block, key, member):
    sub = getattr(paper.control, block)
    bad_value = (-1.0, 1.0, 1.0) if isinstance(getattr(sub, key), tuple) else -1.0
    bad = paper.model_copy(update={"control": paper.control.model_copy(
        update={block: sub.model_copy(update={key: bad_value})})})
    with pytest.raises(ScenarioError) as info:
        tiltri.simulate(bad, law)
    assert info.value.field == f"control.{block}.{key}" and member in str(info.value)


def test_the_cli_runs_a_new_law():
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "run", str(PAPER), "--controller", "indi", "--json"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    record = json.loads(proc.stdout)
    assert record["controller"] == "indi" and record["metrics"]["ise_deg2s"] == pytest.approx(
        tiltri.simulate(PAPER, "indi").metrics.ise_deg2s, rel=1e-12)
