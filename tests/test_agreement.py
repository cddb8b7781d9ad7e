"""The C core against the plain-numpy transcription in tests/reference (two implementations, one answer)."""

from __future__ import annotations

import numpy as np
import pytest

import tiltri
from reference.numpy_loop import _self_test, simulate_reference

from helpers import reference_cfg, scenario_with

STATES = ("Z", "Omega", "zeta", "u", "e1", "e2", "v", "th1_hat", "th2_hat", "r")


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest error relative to the signal's own scale (so near-zero samples do not inflate it)."""
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.fixture(scope="module")
def short():
    return scenario_with(simulation={"duration_s": 2.0})


@pytest.mark.parametrize("controller", ["rastc", "rastc_nocuc", "smc"])
def test_core_matches_numpy_every_state(short, controller):
    ref = simulate_reference(reference_cfg(short), controller)
    res = tiltri.simulate(short, controller, record_weights=True)
    assert len(res.t) == len(ref["t"]) == 2001
    np.testing.assert_array_equal(res.t, ref["t"])
    for name in STATES:
        assert _rel(getattr(res, name), ref[name]) < 1e-9, name


def test_core_matches_numpy_nn_weights(short):
    """RASTC's weights agree; without CUC both implementations keep them at exactly 0; SMC has none."""
    ref = simulate_reference(reference_cfg(short), "rastc")
    res = tiltri.simulate(short, "rastc", record_weights=True)
    assert np.max(np.abs(ref["Theta_hat"])) > 1e-3  # the weights really move
    assert _rel(res.Theta_hat, ref["Theta_hat"]) < 1e-9
    np.testing.assert_allclose(res.theta_norm, np.sqrt(np.sum(ref["Theta_hat"] ** 2, axis=(1, 2))),
                               rtol=1e-9, atol=1e-300)
    ref0 = simulate_reference(reference_cfg(short), "rastc_nocuc")
    res0 = tiltri.simulate(short, "rastc_nocuc", record_weights=True)
    assert np.all(res0.Theta_hat == 0.0) and np.all(ref0["Theta_hat"] == 0.0)
    assert tiltri.simulate(short, "smc", record_weights=True).Theta_hat is None


def test_numpy_transcription_self_test():
    """The transcription's own checks (R^-1, dR/dZ and x2c_dot by finite differences, chi at 0)."""
    assert _self_test() is True


def test_agreement_with_substeps_and_steps():
    """A 4 kHz plant under a 1 kHz controller, three command steps and a non-paper disturbance."""
    s = scenario_with(simulation={"duration_s": 1.5, "plant_step_s": 2.5e-4, "controller_period_s": 1e-3},
                      command={"step_times_s": [0.3, 0.7, 1.1],
                               "values_deg": [[1, 2, 3], [-4, 0, 2], [0, 5, -5], [2, 2, 2]]},
                      disturbance={"offset_n_m": [0.1, -0.2, 0.05], "frequency_rad_s": [3.0, 1.0, 0.2]})
    ref = simulate_reference(reference_cfg(s), "rastc")
    res = tiltri.simulate(s, "rastc")
    for name in STATES:
        assert _rel(getattr(res, name), ref[name]) < 1e-9, name
