"""Torque limits with anti-windup, on the paper scenario (whose start needs ~8 N m)."""

from __future__ import annotations

import numpy as np
import pytest

import tiltri

from helpers import scenario_with


@pytest.fixture(scope="module")
def limited():
    runs = {}
    for aw in (True, False):
        s = scenario_with(control={"torque_limit_n_m": [1.0, 1.0, 1.0], "anti_windup": aw})
        runs[aw] = tiltri.simulate(s, "rastc")
    return runs


def test_the_paper_scenario_hits_the_limit_and_never_exceeds_it(paper_runs, limited):
    assert np.max(np.abs(paper_runs["rastc"].u)) > 5.0  # unlimited, the start needs more than 1 N m
    for res in limited.values():
        assert res.status == "completed"
        assert np.max(np.abs(res.u)) <= 1.0
        assert np.mean(np.abs(res.u) == 1.0) > 0.005  # saturated for a real share of the run


def test_anti_windup_keeps_the_adaptive_gain_and_the_error_small(limited):
    on, off = limited[True], limited[False]
    assert np.max(on.th1_hat) < 0.2 * np.max(off.th1_hat)      # th1_hat does not wind up
    assert on.metrics.ise_rad2s < 0.8 * off.metrics.ise_rad2s  # and tracking recovers sooner
    settled = ((on.t >= 5) & (on.t <= 10)) | (on.t >= 15)
    assert np.rad2deg(np.max(np.abs(on.e1[settled]))) < 0.5


def test_smc_respects_the_limit_and_loses_control_below_the_disturbance():
    res = tiltri.simulate(scenario_with(control={"torque_limit_n_m": [1.5, 1.5, 1.5]}), "smc")
    assert res.status == "completed" and np.max(np.abs(res.u)) <= 1.5
    # 0.8 N m at K_u = 0.9 is less than the 0.5 N m disturbance + 0.15 N m bias + Lambda after 10 s
    res = tiltri.simulate(scenario_with(control={"torque_limit_n_m": [0.8, 0.8, 0.8]}), "smc")
    assert res.status == "diverged" and 10.0 < res.t_stop < 20.0
    # it tips over: the run stops at the attitude envelope with a finite state inside it, no overflow
    assert np.all(np.isfinite(res.x_stop)) and not res.nonfinite and abs(res.x_stop[1]) < np.radians(89.0)
    assert res.reason.startswith("attitude left its envelope") and "the last state inside it" in res.diverged_message


def test_no_limit_is_the_paper(paper, paper_runs):
    res = tiltri.simulate(scenario_with(control={"anti_windup": False}), "rastc")
    np.testing.assert_array_equal(res.u, paper_runs["rastc"].u)
