"""The paper's claims (Section 4.1), checked on its scenario."""

from __future__ import annotations

import numpy as np
import pytest

import tiltri


@pytest.mark.parametrize("controller", tiltri.PAPER_CONTROLLERS)
def test_tracks_within_half_degree_five_seconds_after_each_step(paper_runs, controller):
    res = paper_runs[controller]
    assert res.status == "completed"
    settled = ((res.t >= 5.0) & (res.t <= 10.0)) | (res.t >= 15.0)
    worst = np.rad2deg(np.max(np.abs(res.e1[settled])))
    assert worst < 0.5, f"{controller}: {worst:.3f} deg"


def test_ise_ranks_rastc_then_smc_then_nocuc(paper_runs):
    ise = {k: r.metrics.ise_rad2s for k, r in paper_runs.items()}
    assert ise["rastc"] < ise["smc"] < ise["rastc_nocuc"], ise
    # the reference values of this scenario (docs/model.md); a change here is a change of the model
    assert ise["rastc"] == pytest.approx(2.142277e-3, rel=1e-5)
    assert ise["smc"] == pytest.approx(2.474368e-3, rel=1e-5)
    assert ise["rastc_nocuc"] == pytest.approx(3.467422e-3, rel=1e-5)
    assert paper_runs["rastc"].metrics.ise_deg2s == pytest.approx(ise["rastc"] * (180 / np.pi) ** 2)


def test_smc_chatters_at_least_ten_times_more(paper_runs):
    c_smc = paper_runs["smc"].metrics.chattering
    c_rastc = paper_runs["rastc"].metrics.chattering
    assert c_smc >= 10 * c_rastc, (c_smc, c_rastc)


def test_all_signals_bounded(paper_runs):
    """Figs 6-9: torques, weights, r and zeta, super-twisting gains stay bounded."""
    res = paper_runs["rastc"]
    for name in ("Z", "Omega", "u", "e1", "e2", "v", "th1_hat", "th2_hat", "r", "zeta", "Theta_hat"):
        x = getattr(res, name)
        assert np.all(np.isfinite(x)), name
    assert np.max(np.abs(res.u)) < 20.0          # N m
    assert np.max(res.theta_norm) < 1.0          # N m
    assert 0.0 <= np.min(res.th1_hat) and np.max(res.th1_hat) < 10.0
    assert np.max(np.abs(res.zeta)) < 1.0 and np.max(res.r) < 2.0
