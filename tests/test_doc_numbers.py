"""Every number README.md and docs/*.md quote from a study or a run is what the program computes
now (tests/doc_numbers.py says how a page marks them)."""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
import pytest

import tiltri
from tiltri.studies.cases import CASES
from tiltri.studies.vehicle import VEHICLE_CONDITIONS

from doc_numbers import agrees, check, table_quotes, tolerance, unmarked
from helpers import ROOT

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


@functools.cache
def run(path: str, law: str) -> tiltri.Result:
    """A run of a scenario file of the repository (``"scenarios/vehicle_rotor_fault.toml"``)."""
    return tiltri.simulate(ROOT / path, law)


def _common() -> dict:
    return {"np": np, "math": math, "run": run, "nan": math.nan}


@pytest.fixture(scope="module")
def namespaces(request, paper_runs) -> dict:
    def paper():
        return {**_common(), "R": paper_runs}

    def cases():
        R = {(case, law): tiltri.simulate(ROOT / "scenarios" / f"{case}.toml", law)
             for case in CASES for law in tiltri.PAPER_CONTROLLERS}
        return {**_common(), "R": R}

    def vehicle():
        _, results, rows = request.getfixturevalue("vehicle_study_run")
        by_key = {(r["airframe"], r["controller"], r["condition"]): r for r in rows}
        return {**_common(), "R": results, "rows": rows, "row": lambda *k: by_key[k],
                "done": [r for r in rows if r["status"] == "completed"], "CONDITIONS": VEHICLE_CONDITIONS,
                "climb": lambda res: float(np.max(res.position[0, 2] - res.position[:, 2]))}

    def sensing():
        _, results, rows = request.getfixturevalue("sensing_study_run")
        by_key = {(r["plant"], r["controller"], r["sensing"]): r for r in rows}
        return {**_common(), "R": results, "rows": rows, "row": lambda *k: by_key[k]}

    return {"paper": paper, "cases": cases, "vehicle": vehicle, "sensing": sensing, "run": _common}


def test_every_quoted_number_is_the_program_s(namespaces):
    failures = check(PAGES, namespaces)
    assert not failures, "stale numbers in the docs:\n" + "\n".join(failures)


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.name)
def test_no_number_in_a_checked_region_goes_unmarked(path):
    found = unmarked(path)
    assert not found, f"{path.name}: numbers without a mark (tests/doc_numbers.py): " + ", ".join(
        f"line {line}: {num}" for line, num in found)


def test_the_pages_mark_their_numbers():
    """The pages whose results come from the studies hold marks at all (a page cannot drop them)."""
    counts = {p.name: p.read_text().count("<!--=") for p in PAGES}
    for name in ("README.md", "vehicle.md"):
        assert counts[name] > 0, name


# --- the checker itself ------------------------------------------------------------------------


@pytest.mark.parametrize("text,tol", [("7.033", 5e-4), ("2.1423e-3", 5e-8), ("13", 0.5), ("−0.887", 5e-4),
                                      ("123.5", 0.05)])
def test_a_quote_agrees_to_the_digits_it_shows(text, tol):
    assert tolerance(text) == pytest.approx(tol, rel=1e-6)
    value = float(text.replace("−", "-"))
    assert agrees(text, value + 0.99 * tol) and agrees(text, value - 0.99 * tol)
    assert not agrees(text, value + 1.01 * tol) and not agrees(text, math.nan)
    assert agrees("never", math.nan) and not agrees("never", 1.0)


def test_a_stale_number_and_an_unmarked_one_are_found(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("<!-- numbers -->\nISE 7.033<!--= t: x --> and 7.04<!--= t: x -->, unmarked 57.64 and 0.5 "
                    "and `1.234`.\n\n<!--=table t: {{'a': x}}[{0}] ; - -->\n| k | v | w |\n|---|---|---|\n"
                    "| a | 7.033 | 9.999 |\n| a | 7.1 | 1.0 |\n<!-- end numbers -->\n")
    failures = check([page], {"t": lambda: {"x": 7.0331}})
    assert [f.split(":")[1] for f in failures] == ["2", "8"]  # 7.04 inline, 7.1 in the table's second row
    assert unmarked(page) == [(2, "57.64")]
    assert [q.text for q in table_quotes(page)] == ["7.033", "7.1"]
