"""Every number README.md and docs/*.md quote from a study or a run is what the program computes
now (tests/doc_numbers.py says how a page marks them); a contest, too long to run here, is quoted
from what `make contest` keeps in docs/data/contest, which is checked to be what the contest
writes: of the shipped files, in its layout, its leaderboards recomputed, its first draw rerun."""

from __future__ import annotations

import copy
import csv
import functools
import json
import math
import re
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
from helpers import NAV_ROBUST, ROOT

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
CONTEST_DATA = ROOT / "docs" / "data" / "contest"  #: what `make contest` keeps of out/contest (Makefile)
CONTESTS = ("contest_paper", "contest_vehicle")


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

@functools.cache
def board(name: str, folder: Path = CONTEST_DATA) -> list[dict]:
    """A stored contest's leaderboard.csv, a dict per row, numbers as numbers (``nan`` too)."""
    with open(folder / name / "leaderboard.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    text = {"law", "gains"}
    out = [{k: (v if k in text else int(v) if k in ("runs", "pairs_vs_rastc") else float(v)) for k, v in r.items()}
           for r in rows]
    for r in out:  # the failed runs as a count
        r["failures"] = round(r["failure_rate"] * r["runs"])
    return out


def pick(name: str, gains, law: str, folder: Path = CONTEST_DATA) -> dict:
    """The leaderboard row of a law with its paper or default gains (``gains`` "paper", "default" or
    None) or its gains tuned at w (a number, or text such as "w = 0.1" as a table's key cell has it)."""
    if isinstance(gains, str) and (m := re.fullmatch(r"(?:tuned,?\s*)?w\s*=\s*(\S+)", gains.strip())):
        gains = float(m[1])
    rows = [r for r in board(name, folder) if r["law"] == law and (
        r["gains"] in ("paper", "default") if gains in (None, "paper", "default", "paper/default")
        else r["gains"] == "tuned" and r["effort_weight"] == float(gains))]
    if len(rows) != 1:
        raise KeyError(f"{name}: {law} with gains {gains!r}: {len(rows)} rows")
    return rows[0]


@functools.cache
def tuned(name: str, folder: Path = CONTEST_DATA) -> dict:
    """A stored contest's tuned.json."""
    return json.loads((folder / name / "tuned.json").read_text())


@functools.cache
def contest_runs(name: str, folder: Path = CONTEST_DATA):
    """A stored contest's per-run test results (pandas), as tiltri.contest reads them."""
    from tiltri.contest import read_contest_results

    return read_contest_results(folder / name)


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

        def nav_err(plant, law, after):
            """The largest |nav_attitude - Z| over the axes after ``after`` [s] (wrapped) [deg]."""
            res = results[plant, law, "mpu6000_delay2_bias_eskf"]
            err = np.abs(np.angle(np.exp(1j * (res.nav_attitude - res.Z))))
            return float(np.rad2deg(err[res.t > after].max()))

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
                "flips": flips, "estimate_error_deg": estimate_error_deg, "nav_err": nav_err, "thrust_angle_deg": thrust_angle_deg,
                "EST": est, "poles": poles, "bias_learnt_s": bias_learnt_s, "BIAS": "mpu6000_delay2_bias_mahony"}

    def flight():
        """Table 5 (tiltri flight): rows, row(airframe, law, condition, allocation[, navigation]),
        count(...) of the rows whose keys match, select(...) those rows (on the true state unless
        navigation= says otherwise: "eskf", or ("truth", "eskf") for both), and R the runs of the
        figures' law."""
        _, results, rows = request.getfixturevalue("flight_study_run")
        by_key = {(r["airframe"], r["law"], r["condition"], r["allocation"], r["navigation"]): r for r in rows}

        def select(**keys):
            keys.setdefault("navigation", "truth")
            return [r for r in rows if all(r[k] in (v if isinstance(v, tuple) else (v,)) for k, v in keys.items())]

        return {**_common(), "R": results, "rows": rows, "ROBUST": NAV_ROBUST,
                "row": lambda *k: by_key[k if len(k) == 5 else (*k, "truth")],
                "select": select,
                "count": lambda **keys: len(select(**keys))}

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

    def contest():
        """P(gains, law) and V(gains, law): a row of the torque-level and of the vehicle contest's
        leaderboard (pick); runs(NAME): its per-run test results, failed(NAME) those that did not
        complete; tuned(NAME): its tuned.json; laws(NAME): its laws in order; draw(NAME, i): test
        scenario i of the shipped contest file, as data."""
        return {**_common(), "board": board, "tuned": tuned, "runs": contest_runs,
                "failed": lambda name: (r := contest_runs(name))[r["status"] != "completed"],
                "laws": lambda name: list(dict.fromkeys(r["law"] for r in board(name))),
                "draw": lambda name, i: _shipped(name).test[i].data,
                "P": functools.partial(pick, "contest_paper"), "V": functools.partial(pick, "contest_vehicle")}

    return {"paper": paper, "cases": cases, "vehicle": vehicle, "sensing": sensing, "flight": flight, "gym": gym,
            "campaign": campaign, "contest": contest, "run": _common}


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
                 "campaigns.md", "contest.md"):
        assert counts[name] > 0, name


# --- the stored contest outputs (docs/data/contest) are what the contest writes ------------------


@functools.cache
def _shipped(name: str):
    from tiltri.tune import load_contest

    return load_contest(ROOT / "scenarios" / f"{name}.toml")


@pytest.mark.parametrize("name", CONTESTS)
def test_the_stored_contest_is_of_the_shipped_file_and_laid_out_as_the_contest_writes(name, tmp_path):
    """The stored tuning belongs to the contest file and its scenarios as they are now (a changed
    file, law list or draw changes the digest: rerun `make contest`), and every stored file has the
    layout src/tiltri/contest.py and tune.py write now."""
    import pyarrow.parquet as pq

    from tiltri.contest import CHUNK, LEADERBOARD_COLUMNS, _write_rows, variants
    from tiltri.tune import _tuned_json

    contest, t = _shipped(name), tuned(name)
    head = _tuned_json(contest, [])  # what tune writes, but the tunings
    assert {k: v for k, v in t.items() if k != "tunings"} == {k: v for k, v in head.items() if k != "tunings"}
    assert [(r["law"], r["effort_weight"]) for r in t["tunings"]] == [
        (law, w) for law in contest.spec.laws for w in contest.spec.effort_weights]
    assert all(r["gains"] is not None and 0 < r["evaluations"] <= contest.spec.budget for r in t["tunings"])
    with open(CONTEST_DATA / name / "leaderboard.csv", newline="") as fh:
        assert tuple(next(csv.reader(fh))) == LEADERBOARD_COLUMNS
    n = len(contest.test)
    chunks = sorted((CONTEST_DATA / name / "results").glob("*.parquet"))
    assert [p.name for p in chunks] == [f"chunk-{k:06d}.parquet" for k in range(-(-n // CHUNK))]
    _write_rows(tmp_path / "empty.parquet", [])
    want = pq.read_schema(tmp_path / "empty.parquet")
    assert all(pq.read_schema(p).equals(want, check_metadata=False) for p in chunks)
    df = contest_runs(name)
    names = [v.name for v in variants(contest, t)]
    assert len(df) == n * len(names)
    assert [df[df.scenario == i]["label"].iloc[0] for i in range(n)] == [d.label for d in contest.test]
    assert [b["law"] for b in board(name)] == [v.law for v in variants(contest, t)]


@pytest.mark.parametrize("name", CONTESTS)
def test_the_stored_leaderboard_is_the_one_its_stored_runs_give(name):
    """leaderboard.csv, recomputed from the stored per-run results by the contest's own function
    (medians, bootstrap intervals with the file's seed, paired win rates, Wilcoxon p): the same text."""
    from tiltri.contest import LEADERBOARD_COLUMNS, leaderboard, variants
    from tiltri.studies import metrics_table_csv

    contest = _shipped(name)
    rows = leaderboard(contest_runs(name), [v.name for v in variants(contest, tuned(name))], contest.spec.seed)
    assert metrics_table_csv(rows, LEADERBOARD_COLUMNS) == (CONTEST_DATA / name / "leaderboard.csv").read_text()


@pytest.mark.parametrize("name", CONTESTS)
def test_the_stored_runs_are_what_the_core_runs_now(name):
    """The first test scenario, run again with every law and gains of the stored tuning by the
    contest's own test code: the stored rows (a change of the core's numerics shows here)."""
    from tiltri.contest import _test_chunk, _TestJob, variants

    contest = _shipped(name)
    job = _TestJob(tuple(d.data for d in contest.test), tuple(d.label for d in contest.test),
                   tuple(variants(contest, tuned(name))), contest.gains, contest.spec.failure_value, contest.law_dir)
    again = _test_chunk(job, range(1))
    stored = contest_runs(name)
    stored = stored[stored.scenario == 0].to_dict("records")
    assert len(again) == len(stored)
    for a, b in zip(again, stored):
        assert {k: a[k] for k in ("law", "gains", "effort_weight", "status", "label")} == \
            {k: b[k] for k in ("law", "gains", "effort_weight", "status", "label")}
        for k in ("ise_deg2s", "energy", "chattering", "objective", "t_stop"):
            assert a[k] == pytest.approx(b[k], rel=1e-9, nan_ok=True), (a["law"], a["gains"], a["effort_weight"], k)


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
