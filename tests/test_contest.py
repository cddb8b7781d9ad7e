"""The tuner and the contest: the search finds a known optimum, tunings are reproducible across
worker counts and after a kill, the paired statistics agree with an exact computation and
scipy, the leaderboard with its inputs, and bad contest files are refused naming the field."""

from __future__ import annotations

import itertools
import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from tiltri.cli import main
from tiltri.contest import bootstrap_ci, leaderboard, paired_stats, read_contest_results, run_contest
from tiltri.tune import STATE_FILE, Gain, ContestError, cma_minimize, load_contest, score, tune

from helpers import PAPER, ROOT


# ---- the search ------------------------------------------------------------------------------

def test_cma_finds_the_optimum_of_an_ill_conditioned_quadratic_within_budget():
    opt = np.array([0.31, 0.72, 0.55, 0.18, 0.64])
    scale = 10.0 ** np.arange(5)  # condition number 1e4

    def f(xs):
        return [float(np.sum(scale * (x - opt) ** 2)) for x in xs]

    x, fx, used = cma_minimize(f, [0.5] * 5, budget=1500, seed=[7, 0])
    assert used <= 1500
    assert np.max(np.abs(x - opt)) < 2e-3
    assert fx < 1e-5
    again = cma_minimize(f, [0.5] * 5, budget=1500, seed=[7, 0])
    assert np.array_equal(x, again[0]) and fx == again[1]  # its own seeded stream: reproducible


def test_cma_respects_the_box_and_finds_an_optimum_on_its_edge():
    x, fx, _ = cma_minimize(lambda xs: [float(np.sum(x)) for x in xs], [0.5] * 3, budget=300, seed=1)
    assert np.all(x >= 0.0) and fx < 1e-3


def test_a_single_gain_is_tuned_too():
    x, fx, _ = cma_minimize(lambda xs: [float((x[0] - 0.8) ** 2) for x in xs], [0.2], budget=120, seed=3)
    assert x.shape == (1,) and abs(x[0] - 0.8) < 1e-2


def test_gains_are_searched_in_log_scale_within_their_bounds():
    g = Gain(("control", "k"), "control.k", 0.5, 50.0)
    assert g.value(0.0) == 0.5 and g.value(1.0) == pytest.approx(50.0) and g.value(0.5) == pytest.approx(5.0)
    assert g.value(-3.0) == 0.5 and g.value(7.0) == pytest.approx(50.0)  # clipped to the box
    for v in (0.5, 1.3, 5.0, 49.0):
        assert g.value(g.unit(v)) == pytest.approx(v)
    assert g.unit(1e-6) == 0.0 and g.unit(1e6) == 1.0


def test_a_failed_run_is_worse_than_any_completed_run():
    ok = {"status": "completed", "ise_deg2s": 3.0, "energy": 10.0, "t_stop": 20.0, "duration_s": 20.0}
    assert score(ok, 0.5, 100.0) == 8.0
    assert score({**ok, "ise_deg2s": 1e9}, 0.5, 100.0) == 100.0  # capped at F
    early = {**ok, "status": "diverged", "ise_deg2s": math.nan, "t_stop": 5.0}
    late = {**early, "t_stop": 15.0}
    assert score(early, 0.5, 100.0) == 175.0 and score(late, 0.5, 100.0) == 125.0
    assert score(late, 0.5, 100.0) > score({**ok, "ise_deg2s": 1e9}, 0.5, 100.0)


# ---- paired statistics -----------------------------------------------------------------------

def _exact_wilcoxon_p(d: np.ndarray) -> float:
    """Two-sided exact p of the signed-rank statistic, by enumerating all 2^n sign flips."""
    d = d[d != 0]
    ranks = stats.rankdata(np.abs(d))
    t_obs = ranks[d > 0].sum()
    null = np.array([sum(r for r, s in zip(ranks, signs) if s) for signs in itertools.product((0, 1), repeat=len(d))])
    return min(1.0, 2 * min(np.mean(null <= t_obs), np.mean(null >= t_obs)))


def test_paired_statistics_agree_with_an_exact_enumeration_and_scipy():
    a = np.array([5.1, 6.3, 4.8, 7.9, 5.5, 6.1, 4.2, 6.6, 5.0, 7.2])
    b = a + np.array([0.8, -0.3, 0.9, 0.95, 1.4, 0.05, 1.15, -0.1, 1.45, 0.7])  # distinct |differences|
    win, p = paired_stats(a, b)
    assert win == 0.8  # a lower in 8 of 10 pairs
    assert p == pytest.approx(_exact_wilcoxon_p(a - b), rel=1e-12)
    assert p == pytest.approx(stats.wilcoxon(a, b).pvalue, rel=1e-12)
    assert paired_stats(b, a) == (pytest.approx(0.2), pytest.approx(p))


def test_ties_count_half_a_win_and_identical_samples_give_p_one():
    a = np.array([1.0, 2.0, 3.0, 4.0])
    assert paired_stats(a, a) == (0.5, 1.0)
    win, _ = paired_stats(np.array([1.0, 2.0, 3.0, 5.0]), np.array([1.0, 2.5, 2.0, 6.0]))
    assert win == pytest.approx((2 + 0.5) / 4)
    with pytest.raises(ValueError):
        paired_stats(a, a[:3])


def test_bootstrap_interval_of_the_median_matches_its_large_sample_width():
    rng = np.random.default_rng(3)
    x = rng.normal(10.0, 2.0, 400)
    lo, hi = bootstrap_ci(x, [1, 2])
    assert lo < np.median(x) < hi
    # asymptotic standard error of the median of N(mu, sigma): sigma sqrt(pi / (2 n))
    width = 2 * 1.96 * 2.0 * math.sqrt(math.pi / (2 * 400))
    assert hi - lo == pytest.approx(width, rel=0.3)
    assert bootstrap_ci(x, [1, 2]) == (lo, hi)  # seeded


def test_leaderboard_rows_from_known_runs():
    rows = []
    ise = {"rastc": [4.0, 5.0, 6.0, 7.0], "pid": [3.0, 6.0, 5.0, 2.0]}
    for law, gains in (("rastc", "paper"), ("pid", "default")):
        for i, v in enumerate(ise[law]):
            failed = law == "pid" and i == 3
            rows.append({"scenario": i, "label": f"s{i}", "law": law, "gains": gains, "effort_weight": 0.0,
                         "ise_deg2s": v, "energy": 2.0 * v, "chattering": 1.0, "objective": 1e4 if failed else v,
                         "status": "diverged" if failed else "completed", "t_stop": 1.0, "reason": ""})
    board = leaderboard(pd.DataFrame(rows), ["rastc paper", "pid default"], seed=0)
    r, p = board
    assert r["ise_median_deg2s"] == 5.5 and r["ise_iqr_deg2s"] == 1.5 and r["failure_rate"] == 0.0
    assert p["failure_rate"] == 0.25 and p["ise_median_deg2s"] == 5.0  # completed runs only: 3, 6, 5
    assert p["energy_median"] == 10.0
    assert p["win_rate_vs_rastc"] == 0.5  # 3 < 4 and 5 < 6 win; 6 > 5 and the failure lose
    assert p["wilcoxon_p_vs_rastc"] == paired_stats(np.array([3.0, 6.0, 5.0, 1e4]), np.array(ise["rastc"]))[1]
    assert p["pairs_vs_rastc"] == 4 and math.isnan(r["win_rate_vs_rastc"])


# ---- tuning a small contest ------------------------------------------------------------------

def _contest(folder: Path, budget: int = 16, extra: str = "") -> Path:
    (folder / "short.toml").write_text(textwrap.dedent(f"""\
        extends = "{PAPER}"
        [simulation]
        duration_s = 1.5
        [command]
        step_times_s = [0.75]
        values_deg = [[3.0, 0.0, -2.0], [-3.0, 3.0, 4.0]]
        """))
    (folder / "env.toml").write_text(textwrap.dedent("""\
        name = "env"
        base = "short.toml"
        samples = 10
        seed = 5
        [[parameter]]
        path = "actuator_fault.effectiveness"
        distribution = "uniform"
        low = 0.5
        high = 1.0
        """))
    path = folder / "contest.toml"
    path.write_text(textwrap.dedent(f"""\
        name = "small"
        laws = ["rastc", "pid"]
        budget = {budget}
        effort_weights = [0.0, 1.0]
        seed = 3
        [[train]]
        scenario = "short.toml"
        [[train]]
        campaign = "env.toml"
        samples = 2
        [[test]]
        campaign = "env.toml"
        samples = 4
        first = 2
        [bounds.rastc]
        "control.attitude_gain_1_s[0]" = [5.0, 60.0]
        "control.super_twisting.upsilon1" = [0.5, 8.0]
        [bounds.pid]
        "control.pid.attitude_p_1_s[0]" = [2.0, 40.0]
        "control.pid.rate_p_1_s[0]" = [5.0, 80.0]
        """) + extra)
    return path


def test_tuned_gains_do_not_depend_on_the_number_of_workers(tmp_path):
    contest = load_contest(_contest(tmp_path))
    one = tune(contest, tmp_path / "w1", workers=1, progress=False)
    two = tune(contest, tmp_path / "w2", workers=2, progress=False)
    assert (tmp_path / "w1" / "tuned.json").read_bytes() == (tmp_path / "w2" / "tuned.json").read_bytes()
    assert [(t["law"], t["effort_weight"]) for t in one["tunings"]] == \
        [("rastc", 0.0), ("rastc", 1.0), ("pid", 0.0), ("pid", 1.0)]
    for t in two["tunings"]:
        assert t["evaluations"] <= 16 and t["evaluations"] == t["generations"] * t["population"]
        assert t["history"] == sorted(t["history"], reverse=True)  # best so far never worsens
        bounds = {"control.attitude_gain_1_s[0]": (5, 60), "control.super_twisting.upsilon1": (0.5, 8),
                  "control.pid.attitude_p_1_s[0]": (2, 40), "control.pid.rate_p_1_s[0]": (5, 80)}
        for k, v in t["gains"].items():
            assert bounds[k][0] <= v <= bounds[k][1]
    # the reported objective is the mean over the training scenarios of the capped score
    # (the tuner's runs are the batch engine's: exactly those of a batch of these draws alone, and
    # those of one-world runs to rounding)
    from tiltri.tune import evaluate, evaluate_many, with_gains

    t = two["tunings"][1]  # rastc at w = 1
    datas = [with_gains(d.data, contest.gains["rastc"], t["gains"]) for d in contest.train]
    runs = evaluate_many("rastc", datas)
    assert t["objective"] == np.mean([score(r, 1.0, contest.spec.failure_value) for r in runs])
    alone = np.mean([score(evaluate("rastc", d), 1.0, contest.spec.failure_value) for d in datas])
    assert t["objective"] == pytest.approx(alone, rel=1e-12, abs=0.0)
    assert not (tmp_path / "w2" / STATE_FILE).exists()


def test_a_tuning_on_a_dask_cluster_finds_the_local_gains(tmp_path, dask_scheduler):
    contest = load_contest(_contest(tmp_path, budget=24))  # 4 generations of 6: keys must not collide
    tune(contest, tmp_path / "dask", scheduler=dask_scheduler, progress=False)
    tune(contest, tmp_path / "local", workers=1, progress=False)
    assert (tmp_path / "dask" / "tuned.json").read_bytes() == (tmp_path / "local" / "tuned.json").read_bytes()
    assert json.loads((tmp_path / "local" / "tuned.json").read_text())["tunings"][0]["generations"] == 4


def test_a_killed_tuning_resumes_to_the_same_gains(tmp_path):
    path = _contest(tmp_path, budget=40)
    ref = tmp_path / "ref"
    assert main(["tune", str(path), "--out", str(ref), "--workers", "1"]) == 0
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-m", "tiltri.cli", "tune", str(path), "--out", str(out), "--workers", "2"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 120
    while not (out / STATE_FILE).exists() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert (out / STATE_FILE).exists() and not (out / "tuned.json").exists(), "killed before the end"
    assert main(["tune", str(path), "--out", str(out), "--workers", "2"]) == 0
    assert (out / "tuned.json").read_bytes() == (ref / "tuned.json").read_bytes()


def test_sigterm_stops_a_tuning_with_the_command_that_resumes(tmp_path):
    path = _contest(tmp_path, budget=400)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "tiltri.cli", "tune", str(path), "--out", str(out), "--workers", "2"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (out / STATE_FILE).exists() and time.monotonic() < deadline:
        time.sleep(0.01)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 143
    assert "generations saved" in err and f"tune {path} --out {out} --workers 2" in err


def test_a_contest_tunes_tests_and_writes_its_leaderboard(tmp_path, capsys):
    path = _contest(tmp_path)
    out = tmp_path / "c"
    assert main(["contest", str(path), "--out", str(out), "--workers", "2"]) == 0
    board = pd.read_csv(out / "leaderboard.csv")
    assert list(board["law"]) == ["rastc"] * 3 + ["pid"] * 3
    assert list(board["gains"]) == ["paper", "tuned", "tuned", "default", "tuned", "tuned"]
    df = read_contest_results(out)
    assert len(df) == 4 * 6 and set(df["scenario"]) == {0, 1, 2, 3}
    tuned = json.loads((out / "tuned.json").read_text())
    # the tuned rows ran with the tuned gains: recompute one test run by hand
    # (the batch engine's runs: exactly a batch of it alone, a one-world run to rounding)
    from tiltri.tune import evaluate, evaluate_many, with_gains

    contest = load_contest(path)
    t = tuned["tunings"][2]  # pid at w = 0
    data = with_gains(contest.test[1].data, contest.gains["pid"], t["gains"])
    run, one = evaluate_many("pid", [data])[0], evaluate("pid", data)
    row = df[(df.scenario == 1) & (df.law == "pid") & (df.gains == "tuned") & (df.effort_weight == 0.0)].iloc[0]
    assert row["ise_deg2s"] == run["ise_deg2s"] and row["energy"] == run["energy"]
    assert run["ise_deg2s"] == pytest.approx(one["ise_deg2s"], rel=1e-12, abs=0.0)
    med = board[(board.law == "pid") & (board.gains == "tuned") & (board.effort_weight == 0.0)].iloc[0]
    ok = df[(df.law == "pid") & (df.gains == "tuned") & (df.effort_weight == 0.0) & (df.status == "completed")]
    assert med["ise_median_deg2s"] == pytest.approx(np.median(ok["ise_deg2s"]), rel=1e-9)
    for stem in ("fig_contest_front", "fig_contest_box", "fig_contest_cdf"):
        assert (out / f"{stem}.png").stat().st_size > 10_000
    assert "Leaderboard: small" in capsys.readouterr().out
    # a second call reuses the tuning and every test chunk
    before = {p: p.stat().st_mtime_ns for p in (out / "results").glob("*.parquet")}
    assert main(["contest", str(path), "--out", str(out)]) == 0
    assert before == {p: p.stat().st_mtime_ns for p in (out / "results").glob("*.parquet")}
    # another contest file is refused in the same folder, and nothing there is touched
    (tmp_path / "o").mkdir()
    other = _contest(tmp_path / "o", budget=24)
    tuned_before = (out / "tuned.json").read_bytes()
    assert main(["tune", str(other), "--out", str(out)]) == 2
    assert "holds a tuning of a different contest file" in capsys.readouterr().err
    assert (out / "tuned.json").read_bytes() == tuned_before


# ---- bad contest files -----------------------------------------------------------------------

@pytest.mark.parametrize("change, field", [
    (("budget = 16", "budget = 0"), "budget"),
    (('laws = ["rastc", "pid"]', 'laws = ["rastc", "pidd"]'), "laws[1]"),
    (('laws = ["rastc", "pid"]', 'laws = ["rastc", "pid", "smc"]'), "bounds.smc"),
    (('laws = ["rastc", "pid"]', 'laws = ["rastc"]'), "bounds.pid"),
    (('"control.pid.rate_p_1_s[0]" = [5.0, 80.0]', '"control.pid.rate_p_1_s[0]" = [80.0, 5.0]'),
     "bounds.pid.control.pid.rate_p_1_s[0]"),
    (('"control.pid.rate_p_1_s[0]" = [5.0, 80.0]', '"control.pid.rate_p_1_s[0]" = [0.0, 80.0]'),
     "bounds.pid.control.pid.rate_p_1_s[0]"),
    (('"control.pid.rate_p_1_s[0]" = [5.0, 80.0]', '"vehicle.inertia_kg_m2[0]" = [0.05, 0.2]'),
     "bounds.pid.vehicle.inertia_kg_m2[0]"),
    (('"control.pid.rate_p_1_s[0]" = [5.0, 80.0]', '"control.pid.no_such_gain" = [1.0, 2.0]'),
     "bounds.pid.control.pid.no_such_gain"),
    (('"control.pid.rate_p_1_s[0]" = [5.0, 80.0]', '"control.pid.rate_p_1_s[7]" = [1.0, 2.0]'),
     "bounds.pid.control.pid.rate_p_1_s[7]"),
    (('"control.pid.rate_p_1_s[0]" = [5.0, 80.0]', '"control.anti_windup" = [1.0, 2.0]'),
     "bounds.pid.control.anti_windup"),
    (("first = 2", "first = 1"), "test"),  # draws 1..4 overlap the training draws 0..1
    (("samples = 4\n", "samples = 4\nscenario = \"short.toml\"\n"), "test[0]"),
    (("effort_weights = [0.0, 1.0]", "effort_weights = [0.0, -1.0]"), "effort_weights"),
    (("effort_weights = [0.0, 1.0]", "effort_weights = [1.0, 1.0]"), "effort_weights"),
    (("seed = 3", "seed = 3\nbudjet = 5"), "budjet"),
    (('scenario = "short.toml"', 'scenario = "missing.toml"'), "train[0].scenario"),
    (('campaign = "env.toml"\nsamples = 2', 'campaign = "env.toml"'), "train[1]"),
])
def test_a_bad_contest_file_is_refused_naming_the_field(tmp_path, capsys, change, field):
    path = _contest(tmp_path)
    text = path.read_text()
    assert change[0] in text
    path.write_text(text.replace(change[0], change[1], 1))
    assert main(["tune", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert f"{path}: {field}" in err, err
    assert not (tmp_path / "out").exists()


def test_the_shipped_contests_load_with_disjoint_draws():
    for name, laws in (("contest_paper", 8), ("contest_vehicle", 8)):
        c = load_contest(ROOT / "scenarios" / f"{name}.toml")
        assert len(c.spec.laws) == laws and c.spec.budget > 0
        assert {d.label for d in c.train}.isdisjoint({d.label for d in c.test})
        for law in c.spec.laws:  # each law starts inside its bounds, from its own gains
            x0 = c.x0(law)
            assert np.all((x0 > 0) & (x0 < 1)), (name, law, x0)


def test_the_contest_keys_are_documented():
    from tiltri.tune import ContestFile, Source

    text = (ROOT / "docs" / "contest.md").read_text()
    for key in [*ContestFile.model_fields, *Source.model_fields]:
        assert f"`{key}`" in text, key


def test_a_user_law_enters_the_contest_by_its_spec(tmp_path):
    """The paper's SMC written as a user law (examples/laws/smc.py) is tuned and tested like a core
    law, and with the same gains it gives the core smc's runs exactly."""
    path = _contest(tmp_path, budget=8)
    spec = f"{ROOT / 'examples' / 'laws' / 'smc.py'}:make_smc"
    text = path.read_text().replace('laws = ["rastc", "pid"]', f'laws = ["smc", "{spec}"]')
    text = text.replace("[bounds.rastc]", "[bounds.smc]").replace("[bounds.pid]", f'[bounds."{spec}"]')
    text = text.replace('"control.super_twisting.upsilon1" = [0.5, 8.0]', "")
    text = text.replace('"control.pid.attitude_p_1_s[0]" = [2.0, 40.0]\n"control.pid.rate_p_1_s[0]" = [5.0, 80.0]',
                        '"control.attitude_gain_1_s[0]" = [5.0, 60.0]')
    text = text.replace("effort_weights = [0.0, 1.0]", "effort_weights = [0.0]")
    path.write_text(text)
    out = tmp_path / "out"
    assert main(["contest", str(path), "--out", str(out), "--workers", "2"]) == 0
    df = read_contest_results(out)
    core = df[(df.law == "smc") & (df.gains == "paper")].sort_values("scenario")
    user = df[(df.law == spec) & (df.gains == "default")].sort_values("scenario")
    assert len(user) == 4
    assert np.allclose(user["ise_deg2s"].to_numpy(), core["ise_deg2s"].to_numpy(), rtol=1e-9, atol=0)
    tuned = json.loads((out / "tuned.json").read_text())
    assert [t["law"] for t in tuned["tunings"]] == ["smc", spec]
    assert all(t["evaluations"] > 0 for t in tuned["tunings"])
    bad = path.read_text().replace(f'laws = ["smc", "{spec}"]', 'laws = ["smc", "no_such_module_x:law"]')
    path.write_text(bad.replace(f'[bounds."{spec}"]', '[bounds."no_such_module_x:law"]'))
    assert main(["tune", str(path), "--out", str(tmp_path / "bad")]) == 2


@pytest.mark.parametrize("budget,population,ok", [(5, None, False), (6, None, True), (9, 10, False), (10, 10, True)])
def test_a_budget_below_one_generation_is_refused_at_load(tmp_path, budget, population, ok):
    """Each law has 2 gains: pycma's population is 4 + floor(3 ln 2) = 6, or the file's."""
    extra = "" if population is None else f"population = {population}\n"
    path = _contest(tmp_path, budget=budget)
    text = path.read_text()
    path.write_text(text.replace("seed = 3\n", f"seed = 3\n{extra}", 1))
    if ok:
        assert load_contest(path).spec.budget == budget
        return
    with pytest.raises(ContestError) as info:
        load_contest(path)
    assert info.value.field == "budget" and info.value.value == budget
    assert f"{population or 6} candidates" in info.value.allowed
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "contest", str(path), "--out", str(tmp_path / "o")],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "budget" in proc.stderr and "Traceback" not in proc.stderr
    assert not (tmp_path / "o").exists()
