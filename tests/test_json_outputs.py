"""Every JSON tiltri writes is JSON: no NaN or Infinity as a number, null with a note beside it."""

from __future__ import annotations

import json
import math

import pytest

from tiltri._io import finite_json, json_text


def _strict(text: str):
    """json.loads that refuses NaN, Infinity and -Infinity, as every other JSON reader does."""
    def refuse(name):
        raise ValueError(f"not JSON: {name}")
    return json.loads(text, parse_constant=refuse)


def test_non_finite_values_become_null_with_a_note():
    obj = {"ise": math.nan, "best": math.inf, "worst": -math.inf, "ok": 1.5,
           "history": [1.0, math.nan, 2.0, math.inf], "nested": {"x": math.nan, "name": "smc"}}
    out = _strict(json_text(obj))
    assert out["ise"] is None and out["ise_note"] == "NaN"
    assert out["best"] is None and out["best_note"] == "Infinity"
    assert out["worst"] is None and out["worst_note"] == "-Infinity"
    assert out["ok"] == 1.5 and "ok_note" not in out
    assert out["history"] == [1.0, None, 2.0, None] and out["history_notes"] == {"1": "NaN", "3": "Infinity"}
    assert out["nested"] == {"x": None, "x_note": "NaN", "name": "smc"}


def test_finite_values_are_written_as_json_dumps_writes_them():
    obj = {"a": [1, 2.5, "x", None, True], "b": {"c": 1e-300, "d": -0.0}}
    assert json_text(obj, indent=2) == json.dumps(obj, indent=2)
    assert finite_json(obj) == obj


def test_a_list_of_non_finite_values_at_the_top_keeps_its_notes():
    assert _strict(json_text([math.nan, 1.0])) == {"value": [None, 1.0], "value_notes": {"0": "NaN"}}


@pytest.mark.parametrize("writer", ["contest", "tune", "studies", "campaign", "cli"])
def test_every_json_writer_goes_through_json_text(writer):
    """The modules that write JSON files or lines write them with json_text, never json.dumps."""
    import importlib
    import inspect

    module = {"contest": "tiltri.contest", "tune": "tiltri.tune", "studies": "tiltri.studies._common",
              "campaign": "tiltri.campaign.runner", "cli": "tiltri.cli"}[writer]
    src = inspect.getsource(importlib.import_module(module))
    assert "json_text(" in src
    for line in src.splitlines():  # json.dumps only for hashing or an error record without numbers
        if "json.dumps(" in line:
            assert "sha256" in line or "json.loads(json.dumps(" in line or '"status": "error"' in line, line
