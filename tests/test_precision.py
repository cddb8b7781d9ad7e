"""The float32 build of the laws (the flight build) against the double build."""

from __future__ import annotations

import math

import numpy as np
import pytest

import tiltri

from helpers import ROOT


@pytest.mark.parametrize("controller", tiltri.PAPER_CONTROLLERS)
def test_float32_paper_ise_within_the_documented_bound_of_double(paper, paper_runs, controller):
    f32 = tiltri.simulate(paper, controller, precision="float32")
    f64 = paper_runs[controller]
    assert f32.status == "completed"
    # docs/embedded.md, "Numerics of the float build": within 1e-5 relative for every law
    assert f32.metrics.ise_rad2s == pytest.approx(f64.metrics.ise_rad2s, rel=1e-5)
    settled = ((f32.t >= 5) & (f32.t <= 10)) | (f32.t >= 15)
    assert np.rad2deg(np.max(np.abs(f32.e1[settled]))) < 0.5


def test_float32_is_really_single_precision(paper, paper_runs):
    f32 = tiltri.simulate(paper, "rastc", precision="float32")
    diff = np.max(np.abs(f32.u - paper_runs["rastc"].u))
    assert 1e-9 < diff < 1e-2  # not bit-identical to double, yet the same law


def test_a_state_beyond_float32_is_a_divergence_not_an_error(capsys, tmp_path):
    """On the contest's vehicle INDI's default gains diverge; in float32 the state overflows the
    law's arithmetic before the double plant does: the run is reported diverged, with the reason."""
    from tiltri.cli import main

    # without the attitude envelope (max_pitch_deg = 0), which otherwise stops the run first
    base = ROOT / "scenarios" / "contest" / "vehicle_base.toml"
    path = tmp_path / "unbounded.toml"
    path.write_text(f'extends = "{base}"\n[simulation]\nmax_pitch_deg = 0.0\n')
    res = tiltri.simulate(tiltri.load_scenario(path), "indi", precision="float32")
    assert res.status == "diverged" and 0.5 < res.t_stop < 2.0
    assert "left the range of indi's float32 arithmetic" in res.reason
    bounded = tiltri.simulate(tiltri.load_scenario(base), "indi", precision="float32")
    assert bounded.status == "diverged" and bounded.reason.startswith("attitude left its envelope")
    assert bounded.t_stop <= res.t_stop and abs(bounded.x_stop[1]) < math.radians(89.0)
    assert main(["run", str(path), "--controller", "indi", "--precision", "float32"]) == 3
    assert "diverged" in capsys.readouterr().err
