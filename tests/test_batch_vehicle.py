"""The core's vehicle batch engine from Python (tiltri._core.run_vehicle_batch, tt_batch_vehicle.h):
each scenario's outcome equal to tiltri.simulate's (status, t_stop and the final state bit for bit),
and its indices equal to tiltri.run_metrics' to rounding (the engine sums in time order, numpy
pairwise), for vehicle_real (every world term) and the rotor and servo faults, side by side; and
the same for the position flight stack (passive and active fault tolerance, a landing), the
navigation filter and the sensing stages, whose C glue the engine calls world by world."""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import tiltri
from tiltri import _core
from tiltri.scenario._load import read_toml

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
DEG2 = (180.0 / math.pi) ** 2


def _vehicle(name: str, duration: float = 14.0, **sections) -> tiltri.Scenario:
    """scenarios/NAME.toml run for `duration` s with some entries replaced (section__sub=...)."""
    d = copy.deepcopy(read_toml(SCENARIOS / f"{name}.toml"))
    d.setdefault("simulation", {})["duration_s"] = duration
    for section, values in sections.items():
        target = d
        for part in section.split("__"):
            target = target.setdefault(part, {})
        target.update(copy.deepcopy(values))
    return tiltri.parse_scenario(d, f"{name}.toml")


def _scenarios() -> list[tiltri.Scenario]:
    return [
        _vehicle("vehicle_real"),
        _vehicle("vehicle_real", world__wind={"seed": 7}, vehicle={"initial_attitude_deg": [1.0, -1.5, 2.0]}),
        _vehicle("vehicle_rotor_fault"),
        _vehicle("vehicle_servo_fault"),
        _vehicle("vehicle_real", world__wind={"seed": 3}, **{"vehicle__battery": {"initial_soc": 0.6}}),
        _vehicle("vehicle_paper"),
    ]


@pytest.mark.parametrize("law", ["rastc", "smc", "pid"])
def test_vehicle_batch_equals_simulate_run_by_run(law):
    scenarios = _scenarios()
    results = [r for r, _ in _core.run_vehicle_batch(scenarios, law)]
    completed = 0
    for s, r in zip(scenarios, results, strict=True):
        one = tiltri.simulate(s, law)
        assert r.t_stop == one.t_stop
        assert np.array_equal(np.array(r.x_stop[:20]), one.x_stop)
        assert (r.status == _core.Status.OK) == (one.status == "completed")
        assert r.rows == len(one.t)
        if r.status != _core.Status.OK:
            continue
        completed += 1
        m, status, t_stop, _ = tiltri.run_metrics(s, law)
        assert status == "completed" and t_stop == r.t_stop
        got = {"ise_rad2s": r.ise, "iae": r.iae, "itae": r.itae, "energy": r.energy, "chattering": r.chattering,
               "ise_roll_deg2s": r.ise_axis[0] * DEG2, "ise_pitch_deg2s": r.ise_axis[1] * DEG2,
               "ise_yaw_deg2s": r.ise_axis[2] * DEG2}
        for k, v in got.items():
            assert v == pytest.approx(getattr(m, k), rel=1e-12, abs=0.0), k
    # vehicle_real and its variants fly their 14 s under rastc and pid; under smc every one of these
    # leaves the envelope within 2 s (as tiltri.simulate has it)
    assert completed >= 2 if law != "smc" else completed == 0


def test_vehicle_batch_refuses_what_it_does_not_run():
    real = _vehicle("vehicle_real", 1.0)
    with pytest.raises(ValueError, match="share"):
        _core.run_vehicle_batch([real, _vehicle("vehicle_real", 2.0)], "smc")
    with pytest.raises(ValueError, match="runs the rotor-level vehicle"):
        _core.run_vehicle_batch([tiltri.load_scenario(SCENARIOS / "paper.toml")], "smc")
    with pytest.raises(ValueError, match="unknown controller"):
        _core.run_vehicle_batch([real], "nolaw")
    assert _core.run_vehicle_batch([], "rastc") == []


def _same(a, b) -> bool:
    return a == b or (a != a and b != b)


def _assert_as_run_metrics(s: tiltri.Scenario, law: str, run) -> None:
    """A run_metrics_batch item of s is run_metrics': status, stop time, reason and the response
    indices exactly, the trapezoid indices to 1e-12 relative."""
    m, status, t_stop, reason = run
    want, w_status, w_t_stop, w_reason = tiltri.run_metrics(s, law)
    assert (status, t_stop, reason) == (w_status, w_t_stop, w_reason), s.name
    for k, v in want.as_dict().items():
        got = getattr(m, k)
        if k.startswith(("ise", "iae", "itae", "energy", "chattering")):
            assert got == pytest.approx(v, rel=1e-12, abs=0.0) or _same(got, v), k
        elif isinstance(v, list):
            assert len(got) == len(v) and all(_same(a, b) for a, b in zip(got, v)), k
        else:
            assert _same(got, v), (s.name, k, got, v)


@pytest.mark.parametrize("law", ["rastc_nocuc", "pid"])
def test_run_metrics_batch_on_the_vehicle_equals_run_metrics(law):
    """tiltri.run_metrics_batch of vehicle scenarios (the vehicle's engine, its response windows):
    status, stop time, reason and the step-response and recovery indices as run_metrics gives them
    exactly, the trapezoid indices to 1e-12; a world's result the same alone and beside others."""
    scenarios = [_vehicle("vehicle_rotor_fault", 20.0), _vehicle("vehicle_servo_fault", 20.0),
                 _vehicle("vehicle_real", 14.0 + 6.0), _vehicle("vehicle_paper", 20.0)]
    batch = tiltri.run_metrics_batch(scenarios, law)
    onsets = 0
    for s, (m, status, t_stop, reason) in zip(scenarios, batch, strict=True):
        _assert_as_run_metrics(s, law, (m, status, t_stop, reason))
        onsets += len(m.fault_onsets_s)
        if status == "completed":
            assert m.settling_max_s == m.settling_max_s or m.overshoot_max_pct == m.overshoot_max_pct
    assert onsets >= 1  # the rotor fault at 12 s (both laws hold it): its recovery was followed
    alone = tiltri.run_metrics_batch(scenarios[1:2], law)[0]
    assert [np.float64(x).tobytes() for x in alone[0].as_dict().values() if isinstance(x, float)] == \
        [np.float64(x).tobytes() for x in batch[1][0].as_dict().values() if isinstance(x, float)]


def _edited(name: str, duration: float, edit=None) -> tiltri.Scenario:
    """scenarios/NAME.toml run for `duration` s, its raw table changed by edit(d)."""
    d = copy.deepcopy(read_toml(SCENARIOS / f"{name}.toml"))
    d.setdefault("simulation", {})["duration_s"] = duration
    if edit is not None:
        edit(d)
    return tiltri.parse_scenario(d, f"{name}.toml")


def _flight() -> list[tiltri.Scenario]:
    """The flight stack as the flight study flies it (IMU, Mahony, the waypoint at 10 s), with a
    tail rotor fault at 8 s under passive and active fault tolerance, on the navigation filter, a
    landing, and attitude flight on the filter and with an IMU alone."""
    def fault(active):
        def edit(d):
            d.setdefault("vehicle", {})["faults"] = [{"time_s": 8.0, "rotor": 2, "effectiveness": 0.6}]
            d["fault_tolerance"] = {"allocation": "active" if active else "passive"}
        return edit

    def land(d):
        d["mission"]["legs"] = [{"kind": "land", "start_s": 1.0}]

    def seed(d):
        d.setdefault("world", {}).setdefault("wind", {})["seed"] = 5

    def attitude(d):
        d.pop("mission")
        d.pop("position_control", None)

    def imu(d):
        d["sensors"], d["estimator"] = {"preset": "icm42688p", "seed": 4}, {}

    return [_edited("flight", 12.0), _edited("flight", 12.0, fault(True)), _edited("flight", 12.0, fault(False)),
            _edited("flight_nav", 12.0, seed), _edited("flight", 12.0, land), _edited("flight_nav", 12.0, attitude),
            _edited("vehicle_real", 12.0, imu)]


@pytest.mark.parametrize("law", ["rastc", "pid"])
def test_vehicle_batch_runs_the_flight_stack_and_navigation_as_simulate(law):
    """Every world's outcome and final plant state bit for bit as tiltri.simulate's, its indices
    as run_metrics' (windows exactly, trapezoids to 1e-12), side by side with the others."""
    scenarios = _flight()
    runs = _core.run_vehicle_batch(scenarios, law)
    metrics = tiltri.run_metrics_batch(scenarios, law)
    kinds = set()
    for s, (r, _), (m, status, t_stop, reason) in zip(scenarios, runs, metrics, strict=True):
        one = tiltri.simulate(s, law)
        assert (r.t_stop, r.rows) == (one.t_stop, len(one.t)), s.name
        assert np.array_equal(np.array(r.x_stop[:20]), one.x_stop), s.name
        assert status == one.status
        kinds.add(status)
        _assert_as_run_metrics(s, law, (m, status, t_stop, reason))
    assert "completed" in kinds and kinds & {"landed", "crashed"}, kinds  # the land leg ends on the ground
