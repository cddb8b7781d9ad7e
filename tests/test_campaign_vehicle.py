"""Campaigns over rotor and servo faults: paths into a list of tables, index fields, their refusals."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from tiltri.campaign import CampaignError, load_campaign, min_effectiveness, read_results, run_campaign
from tiltri.scenario import parse_scenario

from helpers import PAPER, ROOT

BASE = f"""
extends = "{PAPER}"
[simulation]
duration_s = {{duration}}
[vehicle]
airframe = "tricopter_tail"
[actuator_fault]
effectiveness = [1.0, 1.0, 1.0]
bias_torque_n_m = [0.0, 0.0, 0.0]
[[vehicle.faults]]
time_s = 1.0
rotor = 2
effectiveness = 0.6
[[vehicle.faults]]
time_s = 1.5
servo = 2
stuck_at_deg = 5.0
"""

ETA = "vehicle.faults[0].effectiveness"
ONSET = "vehicle.faults[0].time_s"
STUCK = "vehicle.faults[1].stuck_at_deg"
ROTOR = "vehicle.faults[0].rotor"
MUST = "must name a number or an element of a numeric vector of the base scenario"


def _parameter(path, **spec) -> str:
    lines = [f'path = "{path}"'] + [f"{k} = {v!r}".replace("'", '"') for k, v in spec.items()]
    return "\n[[parameter]]\n" + "\n".join(lines) + "\n"


FIELDS = (_parameter(ETA, distribution="uniform", low=0.4, high=1.0)
          + _parameter(ONSET, distribution="uniform", low=0.5, high=1.8)
          + _parameter(STUCK, distribution="uniform", low=-10.0, high=10.0))


def write_campaign(folder, parameters=FIELDS, samples=6, chunk=2, duration=2.0, seed=11,
                   controllers=("rastc", "rastc_nocuc", "smc")):
    (folder / "base.toml").write_text(BASE.format(duration=duration))
    path = folder / "campaign.toml"
    path.write_text(f'name = "vehicle"\nbase = "base.toml"\ncontrollers = {list(controllers)!r}\n'.replace("'", '"')
                    + f"samples = {samples}\nseed = {seed}\nchunk_size = {chunk}\n" + parameters)
    return path


def _refusal(path) -> CampaignError:
    with pytest.raises(CampaignError) as info:
        load_campaign(path)
    assert info.value.source == str(path)
    return info.value


def _faults(scenario) -> list[dict]:
    return [f.model_dump() for f in scenario.vehicle.faults]


def test_sampling_a_fault_changes_exactly_its_sampled_fields(tmp_path):
    plan = load_campaign(write_campaign(tmp_path, samples=20))
    assert plan.columns == [ETA, ONSET, STUCK] and plan.integer_columns == []
    base = _faults(parse_scenario(plan.base))
    assert base[0]["effectiveness"] == 0.6 and base[1]["stuck_at_deg"] == 5.0
    for i in range(20):
        values, s = plan.sample(i)
        rng = np.random.default_rng([11, i])  # in the order of the file, from the sample's generator
        want = [rng.uniform(0.4, 1.0), rng.uniform(0.5, 1.8), rng.uniform(-10.0, 10.0)]
        assert [values[ETA], values[ONSET], values[STUCK]] == want
        expected = [dict(base[0], effectiveness=want[0], time_s=want[1]), dict(base[1], stuck_at_deg=want[2])]
        assert _faults(s) == expected
        # everything else is the base scenario's
        d, b = s.model_dump(), parse_scenario(plan.base).model_dump()
        d["vehicle"].pop("faults"), b["vehicle"].pop("faults"), d.pop("name"), b.pop("name")
        assert d == b
        # what the core sees: eta of the tail from the sampled onset, the servo stuck at the drawn angle
        onsets = {t: (eta, mode, value) for t, eta, mode, value in s.vehicle.fault_schedule}
        assert onsets[want[1]][0] == (1.0, 1.0, want[0])
        assert onsets[1.5][1:] == ((0, 0, 2), (0.0, 0.0, np.radians(want[2])))


def test_an_index_field_is_drawn_from_choice_and_stays_an_integer(tmp_path):
    params = FIELDS + _parameter(ROTOR, distribution="choice", values=[0, 1, 2])
    plan = load_campaign(write_campaign(tmp_path, params, samples=24))
    assert plan.columns[-1] == ROTOR and plan.integer_columns == [ROTOR]
    drawn = []
    for i in range(24):
        values, s = plan.sample(i)
        rng = np.random.default_rng([11, i])
        rng.uniform(size=3)  # the three uniform draws before it
        assert values[ROTOR] == [0, 1, 2][int(rng.integers(3))]
        assert type(values[ROTOR]) is int and type(s.vehicle.faults[0].rotor) is int
        assert s.vehicle.faults[0].rotor == values[ROTOR] and s.vehicle.faults[1].servo == 2
        eta = s.vehicle.fault_schedule[-1][1] if s.vehicle.faults[0].time_s > 1.5 else s.vehicle.fault_schedule[0][1]
        assert eta[values[ROTOR]] == values[ETA] and sorted(eta)[1:] == [1.0, 1.0]
        drawn.append(values[ROTOR])
    assert set(drawn) == {0, 1, 2}


@pytest.mark.parametrize("spec,value,allowed", [
    ({"distribution": "choice", "values": [0, 1.5]}, 1.5,
     f"choice value 1.5 is not a whole number; {ROTOR} is a rotor index (allowed: 0, 1, 2)"),
    ({"distribution": "choice", "values": [0.5, 0.75], "relative": True}, 0.75,
     f"relative choice value 0.75 gives 1.5, not a whole number; {ROTOR} is a rotor index (allowed: 0, 1, 2)"),
    ({"distribution": "uniform", "low": 0.0, "high": 2.0}, "uniform",
     f'{ROTOR} is a rotor index (allowed: 0, 1, 2): draw it with distribution = "choice" and whole-number values'),
    ({"distribution": "normal", "mean": 1.0, "std": 0.5, "low": 0.0, "high": 2.0}, "normal",
     f'{ROTOR} is a rotor index (allowed: 0, 1, 2): draw it with distribution = "choice" and whole-number values'),
], ids=["choice", "relative", "uniform", "normal"])
def test_a_non_integer_draw_of_an_index_is_refused(tmp_path, spec, value, allowed):
    err = _refusal(write_campaign(tmp_path, _parameter(ROTOR, **spec).replace("True", "true")))
    assert err.field == f"parameter[0] ({ROTOR})" and err.value == value and err.allowed == allowed


def test_a_relative_index_draw_is_checked_as_the_index_it_gives(tmp_path):
    # relative 0.5 of the base rotor 2 is rotor 1 (fine); 2.0 of it is rotor 4, beyond the airframe
    plan = load_campaign(write_campaign(tmp_path, _parameter(ROTOR, distribution="choice", values=[0.5, 1.0],
                                                             relative=True).replace("True", "true"), samples=12))
    assert {plan.sample(i)[0][ROTOR] for i in range(12)} == {1, 2}
    err = _refusal(write_campaign(tmp_path, _parameter(ROTOR, distribution="choice", values=[1.0, 2.0],
                                                       relative=True).replace("True", "true"), samples=12))
    assert err.value == 2 and err.allowed.startswith(f"relative draw reaches 4 for {ROTOR} (first drawn by sample ")


def _first_sample_drawing(seed, n, values, want):
    return next(i for i in range(n) if values[int(np.random.default_rng([seed, i]).integers(len(values)))] == want)


def test_an_index_beyond_the_airframe_is_refused_naming_sample_parameter_and_value(tmp_path):
    path = write_campaign(tmp_path, _parameter(ROTOR, distribution="choice", values=[0, 1, 3]), samples=30)
    err = _refusal(path)
    first = _first_sample_drawing(11, 30, [0, 1, 3], 3)
    assert err.field == f"parameter[0] ({ROTOR})" and err.value == 3 and type(err.value) is int
    assert err.allowed == (f"choice reaches 3 for {ROTOR} (first drawn by sample {first}): "
                           "the airframe has rotors 0 to 2")
    # from the command line: one line, exit 2, nothing written
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "campaign", str(path), "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and not out.exists()
    assert proc.stderr.startswith(f"error: {path}: parameter[0] ({ROTOR}) = 3: choice reaches 3")


def test_a_servo_fault_on_a_rotor_without_servo_is_refused(tmp_path):
    servo = "vehicle.faults[1].servo"
    err = _refusal(write_campaign(tmp_path, _parameter(servo, distribution="choice", values=[2, 1]), samples=30))
    first = _first_sample_drawing(11, 30, [2, 1], 1)
    assert err.field == f"parameter[0] ({servo})" and err.value == 1
    assert err.allowed == f"choice reaches 1 for {servo} (first drawn by sample {first}): that rotor has no tilt servo"
    err = _refusal(write_campaign(tmp_path, _parameter(servo, distribution="uniform", low=0.0, high=2.0)))
    assert err.value == "uniform" and f"{servo} is the index of a rotor with a tilt servo (allowed: 2)" in err.allowed


@pytest.mark.parametrize("path,allowed", [
    ("vehicle.faults[5].effectiveness",
     f"{MUST}, or a field of one table of a list of tables; vehicle.faults has 2 tables, [0] to [1] (a campaign "
     "samples the fields of the base scenario's tables; it adds none)"),
    ("vehicle.faults",
     f"{MUST}, or a field of one table of a list of tables, such as vehicle.faults[0].time_s; it is a list of tables"),
    ("vehicle.faults[1]",
     f"{MUST}, or a field of one table of a list of tables, such as vehicle.faults[1].time_s; that element is a table"),
    ("vehicle.faults[1].bias_deg", f"{MUST}; it is not set in the base scenario"),  # a stuck_at_deg fault
    ("vehicle.faults[0].stuck", f"{MUST}; it is a boolean"),
    ("vehicle.faults[0].servo", f"{MUST}; it is not set in the base scenario"),  # a rotor fault
    ("vehicle.faults[0].eta", "is not a parameter of the base scenario"),
    ("vehicle.faults[0][1]", "is not a parameter of the base scenario"),
    ("vehicle.faults[x].time_s", "is not a parameter of the base scenario"),
    ("vehicle.inertia_kg_m2[0].x", "is not a parameter of the base scenario"),
], ids=lambda x: x if x.startswith("vehicle.") else "")
def test_a_path_into_the_faults_must_name_one_field_of_one_fault(tmp_path, path, allowed):
    err = _refusal(write_campaign(tmp_path, _parameter(path, distribution="uniform", low=0.5, high=1.0)))
    assert err.field == f"parameter[0] ({path})" and err.value == path and err.allowed == allowed


def test_a_fault_field_is_sampled_once_and_within_its_range(tmp_path):
    err = _refusal(write_campaign(tmp_path, FIELDS + _parameter(ETA, distribution="uniform", low=0.5, high=0.9)))
    assert err.field == f"parameter[3] ({ETA})" and f"parameter[0] ({ETA}) samples already" in err.allowed
    err = _refusal(write_campaign(tmp_path, _parameter(ETA, distribution="uniform", low=0.5, high=1.2)))
    assert err.field == f"parameter[0] ({ETA})" and err.value == 1.2
    assert err.allowed == f"uniform reaches 1.2 for {ETA}, which must be a finite number in [0, 1]"


def test_one_or_two_workers_give_identical_rows_and_min_effectiveness_is_the_rotor_eta(tmp_path):
    params = FIELDS + _parameter(ROTOR, distribution="choice", values=[0, 1, 2])
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    run_campaign(load_campaign(write_campaign(a, params, samples=6, chunk=2)), a / "out", workers=1, progress=False)
    run_campaign(load_campaign(write_campaign(b, params, samples=6, chunk=4)), b / "out", workers=2, progress=False)
    ta, tb = read_results(a / "out"), read_results(b / "out")
    assert ta.schema.field(ROTOR).type == "int64" and ta.schema.field(ETA).type == "double"
    da, db = ta.to_pandas(), tb.to_pandas()
    assert len(da) == 6 * 3 and da.equals(db)
    assert list(da.columns[:6]) == ["sample", "controller", ETA, ONSET, STUCK, ROTOR]
    plan = load_campaign(a / "campaign.toml")
    for i in range(6):
        values = plan.sample(i)[0]
        mine = da[da["sample"] == i]
        assert (mine[ETA] == values[ETA]).all() and (mine[ROTOR] == values[ROTOR]).all()
        assert (mine["min_effectiveness"] == values[ETA]).all()
    assert set(da["status"]) <= {"completed", "diverged"}
    gone = da[da["status"] == "diverged"]
    assert (gone["reason"] != "").all() and gone["ise_rad2s"].isna().all()


def test_min_effectiveness_of_a_vehicle_is_its_smallest_rotor_eta(tmp_path):
    plan = load_campaign(write_campaign(tmp_path))
    d = plan.base
    assert min_effectiveness(parse_scenario(d)) == 0.6
    healthy = dict(d, vehicle=dict(d["vehicle"], faults=()))
    assert min_effectiveness(parse_scenario(healthy)) == 1.0
    servo_only = dict(d, vehicle=dict(d["vehicle"], faults=d["vehicle"]["faults"][1:]))
    assert min_effectiveness(parse_scenario(servo_only)) == 1.0
    two = dict(d, vehicle=dict(d["vehicle"], faults=(*d["vehicle"]["faults"],
                                                   dict(d["vehicle"]["faults"][0], rotor=0, effectiveness=0.3))))
    assert min_effectiveness(parse_scenario(two)) == 0.3


def test_shipped_vehicle_campaign_is_valid():
    plan = load_campaign(ROOT / "scenarios" / "campaign_vehicle.toml", samples=5)
    assert plan.columns == [ETA, ONSET, "vehicle.faults[1].bias_deg"]
    assert plan.campaign.controllers == ("rastc", "rastc_nocuc", "smc") and plan.campaign.samples == 5
    values, s = plan.sample(0)
    assert s.vehicle.airframe.name == "tricopter_tail" and s.vehicle.faults[0].rotor == 2
    assert 0.4 <= values[ETA] <= 1.0 and 2.0 <= values[ONSET] <= 15.0
    assert -10.0 <= values["vehicle.faults[1].bias_deg"] <= 10.0
    assert min_effectiveness(s) == values[ETA]
