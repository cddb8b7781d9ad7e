"""Every number README.md and docs/*.md quote from a study or a run is what the program computes
now (tests/doc_numbers.py says how a page marks them)."""

from __future__ import annotations

import copy
import functools
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

import tiltri
from tiltri import _core
from tiltri.scenario import Estimator, parse_scenario, read_toml
from tiltri.studies._style import steady_window
from tiltri.studies.cases import CASES
from tiltri.studies.sensing import sensing_row
from tiltri.studies.vehicle import VEHICLE_CONDITIONS

from doc_numbers import agrees, check, table_quotes, tolerance, unmarked
from helpers import ROOT

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


@functools.cache
def run(path: str, law: str) -> tiltri.Result:
    """A run of a scenario file of the repository (``"scenarios/vehicle_rotor_fault.toml"``)."""
    return tiltri.simulate(ROOT / path, law)


_VARIANTS: dict = {}


def variant(path: str, law: str, **sections) -> tiltri.Result:
    """A run of a repository scenario file with some of its sections' keys changed (each keyword a
    section, its dict the keys set there): ``variant("scenarios/paper.toml", "rastc",
    command={"transition": "min_jerk", "transition_s": 1.0})``; ``estimator={}`` adds the section."""
    key = (path, law, repr(sorted(sections.items())))
    if key not in _VARIANTS:
        data = read_toml(ROOT / path)
        for section, keys in sections.items():
            data.setdefault(section, {}).update(copy.deepcopy(keys))
        _VARIANTS[key] = tiltri.simulate(parse_scenario(data, f"{path} {sections}"), law)
    return _VARIANTS[key]


def log_bytes(path: str) -> int:
    """The bytes of a scenario's full log (every signal and NN weight) as the run limits count them."""
    s = tiltri.load_scenario(ROOT / path)
    return (s.simulation.n_samples + 1) * _core.log_columns(3 * len(s.control.rbf.centers)) * _core.LOG_ITEM_BYTES


def _common() -> dict:
    return {"np": np, "math": math, "run": run, "variant": variant, "log_bytes": log_bytes, "ROOT": ROOT,
            "nan": math.nan, "LAWS": tiltri.PAPER_CONTROLLERS}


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

        def steady(res):  # the samples of the steady window (15 to 20 s on the paper's command)
            return res.t >= steady_window(res)[0]

        def jitter(plant, law, sensing):
            """Per axis, the standard deviation of the law's torque less its torque with perfect
            sensing over the steady window [N m]."""
            res, ref = results[plant, law, sensing], results[plant, law, "perfect"]
            return np.std((res.u - ref.u)[steady(res)], axis=0)

        def flips(plant, law, sensing):
            """Per axis, the sign changes of e2 (SMC's switchings) per second over the steady window."""
            res = results[plant, law, sensing]
            t0, t1 = steady_window(res)
            return np.sum(np.diff(np.sign(res.e2[steady(res)]), axis=0) != 0, axis=0) / (t1 - t0)

        def estimate_error_deg(res):
            """Per sample, the largest |attitude_estimate - Z| over the axes (wrapped, as Table 4's) [deg]."""
            return np.rad2deg(np.abs(np.angle(np.exp(1j * (res.attitude_estimate - res.Z)))).max(axis=1))

        def thrust_angle_deg(res):
            """Per sample, the angle between the specific force the accelerometer reads (the NED
            acceleration, from the logged velocity, less gravity) and the vertical [deg]."""
            f = np.gradient(res.velocity, res.t, axis=0) - [0.0, 0.0, _core.GRAVITY]  # NED: down is +z
            return np.rad2deg(np.arccos(np.clip(-f[:, 2] / np.linalg.norm(f, axis=1), -1.0, 1.0)))[1:-1]

        est = Estimator()  # the estimator's defaults, as the core's table gives them
        poles = sorted(np.roots([1.0, est.k_p_1_s, est.k_i_1_s2]).real)  # eps'' + k_P eps' + k_I eps = 0

        def bias_learnt_s(fraction):
            """When the linearised estimator's bias error, from the whole bias at rest, falls to
            ``fraction`` of it: (s1 e^(s2 t) - s2 e^(s1 t)) / (s1 - s2) = fraction [s]."""
            s1, s2 = poles
            return brentq(lambda t: (s1 * math.exp(s2 * t) - s2 * math.exp(s1 * t)) / (s1 - s2) - fraction,
                          0.0, 1e3)

        return {**_common(), "R": results, "rows": rows, "row": lambda *k: by_key[k],
                "ch": lambda *k: by_key[k]["chattering"], "ise": lambda *k: by_key[k]["ise_deg2s"],
                "energy": lambda *k: by_key[k]["energy"], "sensing_row": sensing_row, "jitter": jitter,
                "flips": flips, "estimate_error_deg": estimate_error_deg, "thrust_angle_deg": thrust_angle_deg,
                "EST": est, "poles": poles, "bias_learnt_s": bias_learnt_s, "BIAS": "mpu6000_delay2_bias_mahony"}

    def gym():
        from tiltri.gym import AttitudeEnv

        @functools.cache
        def return_and_indices(path, law):
            """The return of an AttitudeEnv episode flown with the torques ``law`` commanded in its
            tiltri.simulate run of ``path`` (a power-of-two torque scale: the replay is exact), and
            -(w_track ISE + w_effort energy) of that run with the environment's weights."""
            res, scale = run(path, law), 64.0
            env = AttitudeEnv(ROOT / path, torque_scale_n_m=scale)
            env.reset()
            total = sum(env.step(u / scale)[1] for u in res.u[:-1])
            return total, -(env.cfg.w_track * res.metrics.ise_rad2s + env.cfg.w_effort * res.metrics.energy)

        return {**_common(), "AttitudeEnv": AttitudeEnv, "return_and_indices": return_and_indices}

    def campaign():
        from tiltri.campaign.config import Parameter

        def window_mass(**bounds):
            """The probability a truncated normal's window holds under the untruncated normal."""
            return Parameter(path="x", distribution="normal", **bounds).window_mass()

        return {**_common(), "window_mass": window_mass}

    return {"paper": paper, "cases": cases, "vehicle": vehicle, "sensing": sensing, "gym": gym,
            "campaign": campaign, "run": _common}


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
    for name in ("README.md", "vehicle.md", "sensing.md", "metrics.md", "model.md", "scenarios.md", "gym.md",
                 "campaigns.md"):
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
