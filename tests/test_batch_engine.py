"""The core's batch engine from Python (tiltri.run_metrics_batch, tt_batch.h): the same outcome as
tiltri.simulate run by run, and the indices of tiltri.metrics.compute_metrics on the full series to
1e-12 relative."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tiltri
from helpers import scenario_with
from tiltri.metrics import compute_metrics

INDICES = ("ise_rad2s", "ise_deg2s", "iae", "itae", "energy", "chattering", "ise_roll_deg2s", "ise_pitch_deg2s",
           "ise_yaw_deg2s")


def _scenarios() -> list[tiltri.Scenario]:
    """Paper scenarios that differ in faults, disturbance phases, uncertainty and initial state; the
    last tips over (a bias torque no law here holds), 8 s each."""
    sim = {"duration_s": 8.0}
    return [
        scenario_with(simulation=sim),
        scenario_with(simulation=sim, actuator_fault={"effectiveness": [0.6, 0.8, 0.7], "bias_torque_n_m": [0.3, -0.2, 0.1]},
                      disturbance={"phase_deg": [30.0, 120.0, -45.0]}),
        scenario_with(simulation=sim, vehicle={"initial_attitude_deg": [4.0, -3.0, 2.0]},
                      uncertainty={"coefficient": 3.0}),
        scenario_with(simulation=sim, disturbance={"offset_n_m": [0.0, 500.0, 0.0]}),
    ]


@pytest.mark.parametrize("law", ["rastc", "rastc_nocuc", "smc"])
def test_batch_equals_simulate_run_by_run(law):
    scenarios = _scenarios()
    batch = tiltri.run_metrics_batch(scenarios, law)
    statuses = []
    for s, (m, status, t_stop, reason) in zip(scenarios, batch, strict=True):
        r = tiltri.simulate(s, law)
        assert (status, t_stop, reason) == (r.status, r.t_stop, r.reason)
        statuses.append(status)
        if status != "completed":
            assert all(math.isnan(getattr(m, k)) for k in INDICES)
            continue
        full = compute_metrics(r.t, r.e1, r.u)  # the series of every sample
        for k in INDICES:
            want = getattr(full, k)
            assert getattr(m, k) == pytest.approx(want, rel=1e-12, abs=0.0), k
        assert math.isnan(m.overshoot_max_pct) and math.isnan(m.settling_max_s)  # not accumulated yet
    assert statuses.count("completed") == 3 and statuses[-1] == "diverged"


def test_batch_refuses_what_it_does_not_run():
    paper = scenario_with(simulation={"duration_s": 1.0})
    with pytest.raises(ValueError, match="share"):
        tiltri.run_metrics_batch([paper, scenario_with(simulation={"duration_s": 2.0})], "smc")
    with pytest.raises(ValueError, match="runs rastc"):
        tiltri.run_metrics_batch([paper], "pid")
    assert tiltri.run_metrics_batch([], "rastc") == []


def test_batch_metrics_of_many_equal_those_of_one():
    """A world's indices do not depend on the worlds beside it (70 worlds: a chunk of 64 and a
    partly filled one)."""
    s = scenario_with(simulation={"duration_s": 2.0})
    one = tiltri.run_metrics_batch([s], "rastc")[0]
    many = tiltri.run_metrics_batch([s] * 70, "rastc")
    assert all(np.array_equal([getattr(m, k) for k in INDICES], [getattr(one[0], k) for k in INDICES])
               and tuple(rest) == one[1:] for m, *rest in many)
