"""Faults that start in flight, and scenario files that extend others."""

from __future__ import annotations

import numpy as np
import pytest

import tiltri
from tiltri import ScenarioError

from helpers import ROOT, paper_dict


def _with_events(events, **fault):
    d = paper_dict()
    d["actuator_fault"].update(fault)
    d["actuator_fault"]["events"] = events
    return tiltri.parse_scenario(d, "test")


def test_fault_at_5s_is_bit_identical_before_and_different_after():
    healthy = _with_events([])
    faulty = _with_events([{"time_s": 5.0, "axis": "roll", "effectiveness": 0.4}])
    a, b = tiltri.simulate(healthy, "rastc"), tiltri.simulate(faulty, "rastc")
    before, after = a.t <= 5.0, a.t > 5.0
    for name in ("Z", "Omega", "u", "e2", "th1_hat", "r", "zeta"):
        np.testing.assert_array_equal(getattr(a, name)[before], getattr(b, name)[before], err_msg=name)
    # the fault takes effect in the first plant step starting at 5 s: from the next sample on
    assert np.all(a.Omega[np.searchsorted(a.t, 5.001)] != b.Omega[np.searchsorted(a.t, 5.001)])
    assert np.max(np.abs(a.u[after] - b.u[after])) > 0.1  # the law compensates a halved actuator


def test_two_events_compile_to_a_schedule():
    s = tiltri.load_scenario(ROOT / "scenarios" / "fault_onset.toml")
    assert s.fault_schedule == [(5.0, (0.5, 1.0, 1.0), (0.0, 0.0, 0.0)), (12.0, (0.5, 1.0, 1.0), (0.0, 0.3, 0.0))]
    res = tiltri.simulate(s, "rastc")
    assert res.status == "completed"
    # one second after the roll fault, and from 5 s after the command step (the pitch fault is at 12 s)
    settled = ((res.t > 6) & (res.t <= 10)) | (res.t >= 15)
    assert np.rad2deg(np.max(np.abs(res.e1[settled]))) < 0.5  # RASTC recovers from both


def test_a_later_event_on_the_same_axis_overrides():
    s = _with_events([{"time_s": 2.0, "axis": "yaw", "effectiveness": 0.6},
                      {"time_s": 2.0, "axis": "yaw", "bias_torque_n_m": -0.1},
                      {"time_s": 8.0, "axis": "yaw", "effectiveness": 0.3}])
    assert s.fault_schedule == [(2.0, (0.9, 0.9, 0.6), (0.15, 0.15, -0.1)), (8.0, (0.9, 0.9, 0.3), (0.15, 0.15, -0.1))]


@pytest.mark.parametrize("event,field,fragment", [
    ({"time_s": 5.0, "axis": "roll", "effectiveness": 0.0}, "actuator_fault.events[0].effectiveness", "(0, 1]"),
    ({"time_s": 5.0, "axis": "up", "effectiveness": 0.5}, "actuator_fault.events[0].axis", "roll"),
    ({"time_s": 5.0, "axis": "roll"}, "actuator_fault.events[0]", "must set"),
    ({"time_s": -1.0, "axis": "roll", "effectiveness": 0.5}, "actuator_fault.events[0].time_s", "[0, inf)"),
])
def test_bad_events_are_named(event, field, fragment):
    with pytest.raises(ScenarioError) as info:
        _with_events([event])
    assert info.value.field == field and fragment in str(info.value)


def test_cases_extend_the_paper_scenario():
    paper = tiltri.load_scenario(ROOT / "scenarios" / "paper.toml")
    case1 = tiltri.load_scenario(ROOT / "scenarios" / "case1.toml")
    case3 = tiltri.load_scenario(ROOT / "scenarios" / "case3.toml")
    assert case1.model_dump(exclude={"name", "description"}) == paper.model_dump(exclude={"name", "description"})
    assert case3.actuator_fault.effectiveness == (0.7, 0.7, 0.7) and case3.uncertainty.coefficient == 3.0
    assert case3.control == paper.control


def test_extends_cycle_is_an_error(tmp_path):
    (tmp_path / "a.toml").write_text('extends = "b.toml"\n')
    (tmp_path / "b.toml").write_text('extends = "a.toml"\n')
    with pytest.raises(ScenarioError, match="cycle"):
        tiltri.load_scenario(tmp_path / "a.toml")
