"""The core's batch engine from Python (tiltri.run_metrics_batch, tt_batch.h): for every law of the
core, the same outcome as tiltri.run_metrics run by run, the step-response and recovery indices
exactly, the trapezoid indices of compute_metrics on the full series to 1e-12 relative; a world's
result the same whatever the batch it runs in (its size, its order, the worlds that stop beside it)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tiltri
from helpers import ROOT, paper_dict


def scenario_with(**sections) -> tiltri.Scenario:
    """The paper scenario with sections updated or added."""
    d = paper_dict()
    for section, values in sections.items():
        d.setdefault(section, {}).update(values)
    return tiltri.parse_scenario(d, "test")

TRAPEZOID = ("ise_rad2s", "ise_deg2s", "iae", "itae", "energy", "chattering", "ise_roll_deg2s", "ise_pitch_deg2s",
             "ise_yaw_deg2s")
EVENTS = [{"time_s": 3.0, "axis": "roll", "effectiveness": 0.5},
          {"time_s": 4.5, "axis": "pitch", "bias_torque_n_m": 0.3}]


def _scenarios() -> list[tiltri.Scenario]:
    """Seven paper scenarios, 6 s each (a lane remainder of the engine's vectors), that differ in
    what the engine must follow: faults in flight, disturbance, uncertainty, initial state, sensing
    (IMU noise and a gyro low-pass; the Mahony estimator), a torque limit, a computation delay;
    the last tips over (a bias torque beyond its torque limit)."""
    sim = {"duration_s": 6.0}
    cmd = {"step_times_s": [2.0, 4.0], "values_deg": [[3.0, 0.0, -2.0], [-3.0, 3.0, 4.0], [0.0, 0.0, 0.0]]}
    sensed = {"preset": "icm42688p", "seed": 3, "gyro_cutoff_hz": 40.0}
    return [
        scenario_with(simulation=sim, command=cmd),
        scenario_with(simulation=sim, actuator_fault={"effectiveness": [1.0, 1.0, 1.0], "bias_torque_n_m": [0.0] * 3,
                                                      "events": EVENTS}),
        scenario_with(simulation=sim, actuator_fault={"effectiveness": [0.6, 0.8, 0.7], "bias_torque_n_m": [0.3, -0.2, 0.1]},
                      disturbance={"phase_deg": [30.0, 120.0, -45.0]}, command=cmd),
        scenario_with(simulation=sim, sensors=sensed, control={"torque_limit_n_m": [3.0] * 3, "anti_windup": True}),
        scenario_with(simulation=sim, sensors=dict(sensed, seed=4), estimator={},
                      actuator_fault={"effectiveness": [1.0, 1.0, 1.0], "bias_torque_n_m": [0.0] * 3, "events": EVENTS}),
        scenario_with(simulation=dict(sim, computation_delay=True), vehicle={"initial_attitude_deg": [4.0, -3.0, 2.0]},
                      uncertainty={"coefficient": 3.0}),
        scenario_with(simulation=sim, disturbance={"offset_n_m": [0.0, 500.0, 0.0]},
                      control={"torque_limit_n_m": [3.0] * 3}),
    ]


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def _assert_equal_metrics(m, want, law):
    for k, v in want.as_dict().items():
        got = getattr(m, k)
        if k in TRAPEZOID:
            assert got == pytest.approx(v, rel=1e-12, abs=0.0) or _same(got, v), (law, k)
        elif isinstance(v, list):
            assert len(got) == len(v) and all(_same(a, b) for a, b in zip(got, v)), (law, k)
        else:
            assert _same(got, v), (law, k, got, v)


@pytest.mark.parametrize("law", tiltri.CORE_CONTROLLERS)
def test_batch_equals_run_metrics_for_every_law(law):
    scenarios = _scenarios()
    batch = tiltri.run_metrics_batch(scenarios, law)
    outcomes = []
    for s, (m, status, t_stop, reason) in zip(scenarios, batch, strict=True):
        want, w_status, w_t_stop, w_reason = tiltri.run_metrics(s, law)
        assert (status, t_stop, reason) == (w_status, w_t_stop, w_reason), (law, s.name)
        _assert_equal_metrics(m, want, law)
        outcomes.append(status)
    assert outcomes[-1] == "diverged" and outcomes.count("completed") >= 4, outcomes
    # the response indices were followed, not left NaN: the two steps of the first scenario, the
    # onsets of the second
    first, second = batch[0][0], batch[1][0]
    if batch[0][1] == "completed":
        assert not math.isnan(first.overshoot_max_pct)
    if batch[1][1] == "completed":
        assert first.fault_onsets_s == () and second.fault_onsets_s == (3.0, 4.5)


def test_response_indices_against_the_full_series():
    """compute_metrics on the series tiltri.simulate logs (numpy) and the engine's windows agree exactly."""
    s = _scenarios()[0]
    r = tiltri.simulate(s, "smc")
    full = tiltri.metrics.compute_metrics(r.t, r.e1, r.u, y_d=r.y_d, setpoints=s.setpoints, fault_onsets=s.fault_onsets)
    m = tiltri.run_metrics_batch([s], "smc")[0][0]
    for k in ("overshoot_roll_pct", "overshoot_pitch_pct", "overshoot_yaw_pct", "settling_roll_s", "settling_pitch_s",
              "settling_yaw_s", "settling_max_s"):
        assert _same(getattr(m, k), getattr(full, k)), k
    assert full.overshoot_max_pct > 0 and full.settling_pitch_s > 0


def _envelope(n: int, duration: float = 2.0) -> list[tiltri.Scenario]:
    rng = np.random.default_rng(7)
    return [scenario_with(simulation={"duration_s": duration},
                          actuator_fault={"effectiveness": list(rng.uniform(0.5, 1.0, 3)),
                                          "bias_torque_n_m": list(rng.uniform(-0.5, 0.5, 3))},
                          vehicle={"initial_attitude_deg": list(rng.uniform(-5, 5, 3))}) for _ in range(n)]


def _key(result):
    m, *rest = result
    return tuple(np.float64(v).tobytes() if isinstance(v, float) else v for v in m.as_dict().values()
                 if not isinstance(v, list)) + tuple(rest)


@pytest.mark.parametrize("law", ["rastc", "pid"])
def test_batch_size_and_order_do_not_change_a_world(law):
    """64 worlds in one batch, in two (7 + 57), one by one and in reverse order: bit for bit the
    same result for each world."""
    worlds = _envelope(64)
    whole = [_key(r) for r in tiltri.run_metrics_batch(worlds, law)]
    split = [_key(r) for r in tiltri.run_metrics_batch(worlds[:7], law) + tiltri.run_metrics_batch(worlds[7:], law)]
    reverse = [_key(r) for r in tiltri.run_metrics_batch(worlds[::-1], law)][::-1]
    alone = [_key(tiltri.run_metrics_batch([w], law)[0]) for w in worlds[::9]]
    assert whole == split == reverse
    assert alone == whole[::9]


def test_a_world_that_stops_leaves_the_others_unchanged():
    worlds = _envelope(9)
    before = [_key(r) for r in tiltri.run_metrics_batch(worlds, "smc")]
    tipping = scenario_with(simulation={"duration_s": 2.0}, disturbance={"offset_n_m": [0.0, 500.0, 0.0]})
    after = tiltri.run_metrics_batch(worlds[:4] + [tipping] + worlds[4:], "smc")
    assert after[4][1] == "diverged" and after[4][2] < 0.5
    assert [_key(r) for r in after[:4] + after[5:]] == before


def test_batch_refuses_what_it_does_not_run():
    paper = scenario_with(simulation={"duration_s": 1.0})
    with pytest.raises(ValueError, match="share"):
        tiltri.run_metrics_batch([paper, scenario_with(simulation={"duration_s": 2.0})], "smc")
    vehicle = tiltri.load_scenario(ROOT / "scenarios" / "vehicle_paper.toml")
    with pytest.raises(ValueError, match="one plant"):
        tiltri.run_metrics_batch([paper, vehicle], "rastc")
    flight = tiltri.load_scenario(ROOT / "scenarios" / "flight.toml")  # the position stack on the vehicle's engine
    assert tiltri.run_metrics_batch([flight], "rastc")[0][1] == "completed"

    class Zero:  # a law in Python: called back from C, not a batch engine's law
        def init(self):
            return None

        def step(self, state, meas, ref, dt):
            return (0.0, 0.0, 0.0), state

    with pytest.raises(ValueError, match="core's laws"):
        tiltri.run_metrics_batch([paper], Zero())
    assert tiltri.run_metrics_batch([], "rastc") == []
