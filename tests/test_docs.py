"""The documentation says what the code does: citations resolve, names exist, references are complete."""

from __future__ import annotations

import re

import pytest

from tiltri.scenario import Scenario

from helpers import ROOT

SOURCES = [p for d in ("core", "src", "tests", "examples", "benchmarks", "docs") for p in (ROOT / d).rglob("*")
           if p.suffix in (".c", ".h", ".py", ".md", ".toml") and p.name != "test_docs.py"] + [ROOT / "README.md"]


def test_no_citation_of_a_file_outside_the_repository():
    for path in SOURCES:
        assert "NOTES" not in path.read_text(), f"{path} cites a notes file the repository does not have"


def test_every_cited_departure_of_model_md_exists():
    model = (ROOT / "docs" / "model.md").read_text()
    labels = set(re.findall(r"^\d\. \*\*(D\d)\.", model, flags=re.M))
    assert labels == {f"D{i}" for i in range(1, 8)}
    cited = {m for p in SOURCES for m in re.findall(r"docs/model\.md (D\d)", p.read_text())}
    cited |= {m for m in re.findall(r"# .*\b(D\d)\b", (ROOT / "tests/reference/numpy_loop.py").read_text())}
    assert cited and cited <= labels


def test_every_tt_name_in_a_c_comment_is_defined():
    defined = set()
    for path in (ROOT / "core").rglob("*.[ch]"):
        text = path.read_text()
        defined |= set(re.findall(r"#(?:define|ifdef|ifndef) (TT_\w+)", text))  # ifdef: build options
        defined |= set(re.findall(r"\b(TT_[A-Z0-9_]+)\s*=", text))  # enum members
    for path in (ROOT / "core").rglob("*.[ch]"):
        for comment in re.findall(r"/\*.*?\*/", path.read_text(), flags=re.S):
            for name in re.findall(r"\bTT_[A-Z][A-Z0-9_]+\b", comment):
                if name.endswith("_"):  # a family, TT_SENSORS_*
                    assert any(d.startswith(name) for d in defined), name
                    continue
                assert name in defined, f"{path.name} mentions {name}, which the core does not define"


def _leaf_fields(model, prefix=""):
    for name, field in model.model_fields.items():
        ann = field.annotation
        sub = next((a for a in (ann, *getattr(ann, "__args__", ())) if isinstance(a, type) and hasattr(a, "model_fields")),
                   None)
        if sub is not None and name != "events":
            yield from _leaf_fields(sub, f"{prefix}{name}.")
        else:
            yield prefix + name


@pytest.mark.parametrize("path", list(_leaf_fields(Scenario)))
def test_scenario_reference_documents_every_field(path):
    text = (ROOT / "docs" / "scenarios.md").read_text()
    key = path.rsplit(".", 1)[-1].rstrip("_")  # lambda_ is the file's lambda
    assert f"`{key}`" in text, f"docs/scenarios.md does not document {path}"
