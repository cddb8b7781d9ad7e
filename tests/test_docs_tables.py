"""docs/scenarios.md's generated key tables are what the core's tables say (run `make docs`)."""

from pathlib import Path

from tiltri import _core, docs_tables

PAGE = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"


def test_the_page_is_not_stale():
    text = PAGE.read_text()
    assert "<!-- tables: laws -->" in text
    assert docs_tables.render(text) == text, "docs/scenarios.md is stale: run `make docs`"


def test_every_law_beyond_the_paper_has_its_table_with_each_key():
    text = docs_tables.law_tables()
    for law, entry in _core.LAW_INFO.items():
        if entry.paper:
            continue
        assert f"`[control.{law}]`" in text
        for m in _core.TABLES[entry.params_type].members:
            if m.param and m.key.startswith(f"control.{law}."):
                assert f"| `{m.key.split('.')[-1]}` | `{m.name}` | {m.unit} |" in text


def test_a_changed_default_makes_the_page_stale(monkeypatch):
    import dataclasses

    t = _core.TABLES["tt_stsmc_params"]
    changed = dataclasses.replace(t, members=tuple(dataclasses.replace(m, default=(9.0,)) if m.name == "k1" else m
                                                   for m in t.members))
    monkeypatch.setitem(_core.TABLES, "tt_stsmc_params", changed)
    text = PAGE.read_text()
    assert docs_tables.render(text) != text


def test_every_generated_section_key_is_a_key_of_its_scenario_model():
    """The keys the page lists for a section are the fields of the section's model, with the range
    the model enforces (a value just outside the table's bound is refused)."""
    from tiltri.scenario import Disturbance, Estimator, UnmodeledDynamics, Uncertainty

    for section, model in (("disturbance", Disturbance), ("uncertainty", Uncertainty),
                           ("unmodeled_dynamics", UnmodeledDynamics), ("estimator", Estimator)):
        keys = [line.split("`")[1] for line in docs_tables.section_table(section).splitlines()[2:]]
        assert keys and set(keys) <= set(model.model_fields), section
    import pydantic
    import pytest

    with pytest.raises(pydantic.ValidationError, match=r"\(0, inf\)"):
        UnmodeledDynamics(decay_1_s=0.0)
    with pytest.raises(pydantic.ValidationError, match=r"\[0, inf\)"):
        Uncertainty(frequency_rad_s=-1e-9)
