"""Scenario loading: the paper values, SI conversion, and clear errors for bad input."""

from __future__ import annotations

import numpy as np
import pytest

import tiltri
from tiltri import ScenarioError

from helpers import PAPER, paper_dict


def test_paper_values_in_si(paper):
    assert paper.simulation.n_samples == 20000 and paper.simulation.substeps == 1
    np.testing.assert_allclose(paper.initial_state, np.deg2rad([-2, 2, 0, 0, 0, 0, 0]))
    np.testing.assert_allclose(paper.command_values, np.deg2rad([[3, 0, -2], [-3, 3, 4]]))
    np.testing.assert_array_equal(paper.model_inertia, [0.1, 0.2, 0.1])
    assert paper.actuator_fault.effectiveness == (0.9, 0.9, 0.9)
    assert paper.control.rbf.centers == (-5, -4, -3, -2, -1, 1, 2, 3, 4, 5)


def _write(tmp_path, text):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


def _replace(tmp_path, old, new):
    text = PAPER.read_text()
    assert old in text, old
    return _write(tmp_path, text.replace(old, new, 1))


@pytest.mark.parametrize("old,new,field,fragment", [
    ("effectiveness = [0.9, 0.9, 0.9]", "effectiveness = [0.9, 0.0, 0.9]", "actuator_fault.effectiveness[1]", "(0, 1]"),
    ("effectiveness = [0.9, 0.9, 0.9]", "effectiveness = [1.2, 0.9, 0.9]", "actuator_fault.effectiveness[0]", "(0, 1]"),
    ("inertia_kg_m2 = [0.1, 0.2, 0.1]", "inertia_kg_m2 = [0.1, -0.2, 0.1]", "vehicle.inertia_kg_m2[1]", "(0, inf)"),
    ("width = 1.0", "width = 1.0\nheight = 2.0", "control.rbf.height", "unknown key"),
    ("plant_step_s = 0.001", "plant_step_s = 0.0003", "simulation.controller_period_s", "whole number"),
    ("decay_1_s = 0.5", "decay_1_s = 'fast'", "control.dynamic_signal.decay_1_s",
     'expected a number in (0, inf), got "fast"'),
    ("step_times_s = [10.0]", "step_times_s = [10.0, 12.0]", "command.values_deg", "expected 3 rows (one more than"),
    ("initial_attitude_deg = [-2.0, 2.0, 0.0]", "initial_attitude_deg = [-2.0, 95.0, 0.0]",
     "vehicle.initial_attitude_deg", "(-90, 90)"),
])
def test_bad_values_name_file_field_value_and_range(tmp_path, old, new, field, fragment):
    path = _replace(tmp_path, old, new)
    with pytest.raises(ScenarioError) as info:
        tiltri.load_scenario(path)
    err = info.value
    assert err.source == str(path) and err.field == field
    assert str(path) in str(err) and field in str(err) and fragment in str(err)


def test_unknown_key_lists_the_allowed_ones(tmp_path):
    path = _replace(tmp_path, "[vehicle]", "[vehicle]\nwingspan_m = 1.5")
    with pytest.raises(ScenarioError, match=r"vehicle\.wingspan_m = 1\.5: unknown key \(allowed: inertia_kg_m2"):
        tiltri.load_scenario(path)


def test_malformed_toml_and_missing_file(tmp_path):
    with pytest.raises(ScenarioError, match="not valid TOML"):
        tiltri.load_scenario(_write(tmp_path, "[vehicle\ninertia = 1"))
    with pytest.raises(ScenarioError, match="cannot be read"):
        tiltri.load_scenario(tmp_path / "nope.toml")


def test_missing_section_is_named():
    d = paper_dict()
    del d["control"]["smc"]
    with pytest.raises(ScenarioError, match=r"control\.smc: required key is missing"):
        tiltri.parse_scenario(d, "x.toml")


def test_scenario_is_frozen(paper):
    from pydantic import ValidationError

    with pytest.raises(ValidationError, match="frozen"):
        paper.simulation.duration_s = 3.0  # type: ignore[misc]
