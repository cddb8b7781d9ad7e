"""Campaigns: validation before any run, determinism, resume after SIGKILL, a real Dask cluster."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from tiltri.campaign import CampaignError, load_campaign, read_results, run_campaign

from helpers import PAPER, ROOT

CAMPAIGN = """
name = "test"
base = "short.toml"
controllers = ["rastc", "smc"]
samples = {samples}
seed = 7
chunk_size = {chunk}

[[parameter]]
path = "actuator_fault.effectiveness"
distribution = "uniform"
low = 0.5
high = 1.0

[[parameter]]
path = "actuator_fault.bias_torque_n_m[2]"
distribution = "uniform"
low = -0.5
high = 0.5

[[parameter]]
path = "uncertainty.coefficient"
distribution = "normal"
mean = 2.0
std = 0.5

[[parameter]]
path = "disturbance.frequency_rad_s"
distribution = "choice"
values = [0.25, 0.5, 1.0]

[[parameter]]
path = "vehicle.inertia_kg_m2"
distribution = "uniform"
relative = true
low = 0.8
high = 1.2
"""


def write_campaign(folder, samples=24, chunk=5, duration=2.0, extra=""):
    (folder / "short.toml").write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = {duration}\n')
    path = folder / "campaign.toml"
    path.write_text(CAMPAIGN.format(samples=samples, chunk=chunk) + extra)
    return path


def rows(out):
    """The results as dicts, NaN (an index that does not apply, e.g. the settling time of a run
    that ends before settling) as None so that equal rows compare equal."""
    t = read_results(out)
    return [{k: (None if isinstance(v, float) and v != v else v) for k, v in r.items()} for r in t.to_pylist()]


def test_sampling_is_reproducible_and_within_the_envelope(tmp_path):
    plan = load_campaign(write_campaign(tmp_path))
    v3, s3 = plan.sample(3)
    assert plan.sample(3)[0] == v3
    assert set(v3) == {"actuator_fault.effectiveness[0]", "actuator_fault.effectiveness[1]",
                       "actuator_fault.effectiveness[2]", "actuator_fault.bias_torque_n_m[2]",
                       "uncertainty.coefficient", "disturbance.frequency_rad_s[0]", "disturbance.frequency_rad_s[1]",
                       "disturbance.frequency_rad_s[2]", "vehicle.inertia_kg_m2[0]", "vehicle.inertia_kg_m2[1]",
                       "vehicle.inertia_kg_m2[2]"}
    draws = [plan.sample(i)[0] for i in range(200)]
    k = np.array([d["actuator_fault.effectiveness[1]"] for d in draws])
    assert 0.5 <= k.min() and k.max() <= 1.0 and abs(k.mean() - 0.75) < 0.03
    assert {d["disturbance.frequency_rad_s[0]"] for d in draws} == {0.25, 0.5, 1.0}
    j = np.array([d["vehicle.inertia_kg_m2[1]"] for d in draws])
    assert 0.16 <= j.min() and j.max() <= 0.24  # 0.2 kg m^2 +- 20 %
    # the laws keep the nominal inertia while the vehicle's varies
    assert s3.model_inertia.tolist() == [0.1, 0.2, 0.1] and s3.vehicle.inertia_kg_m2 != (0.1, 0.2, 0.1)
    assert s3.actuator_fault.effectiveness[0] == v3["actuator_fault.effectiveness[0]"]


def test_one_or_two_workers_and_any_chunking_give_identical_rows(tmp_path):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    for d in (a, b, c):
        d.mkdir()
    run_campaign(load_campaign(write_campaign(a, chunk=5)), a / "out", workers=1, progress=False)
    run_campaign(load_campaign(write_campaign(b, chunk=5)), b / "out", workers=2, progress=False)
    run_campaign(load_campaign(write_campaign(c, chunk=7)), c / "out", workers=2, progress=False)
    ra, rb, rc = rows(a / "out"), rows(b / "out"), rows(c / "out")
    assert len(ra) == 24 * 2 and ra == rb == rc
    assert [(r["sample"], r["controller"]) for r in ra] == [(i, k) for i in range(24) for k in ("rastc", "smc")]
    assert all(r["status"] == "completed" and r["ise_rad2s"] > 0 for r in ra)
    summary = (a / "out" / "summary.csv").read_text().splitlines()
    assert summary[0] == "controller,runs,success_rate,ise_median_deg2s,ise_p95_deg2s,ise_worst_deg2s,chattering_median"
    assert summary[1].startswith("rastc,24,1,") and summary[2].startswith("smc,24,1,")
    deg2 = (180.0 / np.pi) ** 2  # summary.csv gives ISE in deg^2 s, as the study tables do
    for line in summary[1:]:
        law, _, _, median, p95, worst, _ = line.split(",")
        ise = np.array([r["ise_rad2s"] for r in ra if r["controller"] == law]) * deg2
        assert float(median) == pytest.approx(np.median(ise), rel=1e-9)
        assert float(p95) == pytest.approx(np.percentile(ise, 95), rel=1e-9)
        assert float(worst) == pytest.approx(ise.max(), rel=1e-9)
    for stem in ("ise_cdf", "ise_vs_min_effectiveness"):
        assert (a / "out" / f"{stem}.png").exists() and (a / "out" / f"{stem}.pdf").exists()


def test_a_campaign_on_the_batch_engine_gives_the_one_world_rows(tmp_path):
    """run_chunk sends the torque-level runs through the batch engine: each row as tiltri.run_metrics
    gives it for that sample (status, t_stop, reason and the response indices exactly, the
    trapezoid indices to 1e-12 relative)."""
    import tiltri
    from tiltri.campaign.runner import run_chunk

    plan = load_campaign(write_campaign(tmp_path, samples=9, chunk=9, duration=1.0))
    got = run_chunk(plan, range(9))
    assert len(got) == 18
    for row in got:
        m, status, t_stop, reason = tiltri.run_metrics(plan.sample(row["sample"])[1], row["controller"])
        assert (row["status"], row["t_stop"], row["reason"]) == (status, t_stop, reason)
        for k, v in m.as_dict().items():
            if isinstance(v, list):
                continue
            if k in ("overshoot_max_pct", "settling_max_s", "recovery_s") or k.startswith(("overshoot", "settling")):
                assert row[k] == v or (v != v and row[k] != row[k]), k
            else:
                assert row[k] == pytest.approx(v, rel=1e-12, abs=0.0), k


def test_sigkill_half_way_then_rerun_loses_and_duplicates_nothing(tmp_path):
    path = write_campaign(tmp_path, samples=600, chunk=10, duration=1.0)
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "tiltri.cli", "campaign", str(path), "--out", str(out), "--workers", "1"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(list((out / "results").glob("chunk-*.parquet"))) < 3:
        time.sleep(0.01)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    written = len(list((out / "results").glob("chunk-*.parquet")))
    assert 3 <= written < 60, f"the kill must land half-way ({written} of 60 chunks)"
    assert subprocess.run(cmd, capture_output=True).returncode == 0
    resumed = rows(out)
    assert len(resumed) == 600 * 2
    assert len({(r["sample"], r["controller"]) for r in resumed}) == 1200
    ref = tmp_path / "ref"
    run_campaign(load_campaign(path), ref, workers=2, progress=False)
    assert resumed == rows(ref)


def test_real_dask_cluster_gives_the_local_results(tmp_path, dask_scheduler):
    path = write_campaign(tmp_path, samples=20, chunk=4)
    run_campaign(load_campaign(path), tmp_path / "dask", scheduler=dask_scheduler, progress=False)
    run_campaign(load_campaign(path), tmp_path / "local", workers=1, progress=False)
    assert rows(tmp_path / "dask") == rows(tmp_path / "local")


@pytest.mark.parametrize("extra,entry,fragment", [
    ('\n[[parameter]]\npath = "vehicle.wingspan_m"\ndistribution = "uniform"\nlow = 1.0\nhigh = 2.0\n',
     "parameter[5] (vehicle.wingspan_m)", "not a parameter"),
    ('\n[[parameter]]\npath = "actuator_fault.effectiveness[0]"\ndistribution = "uniform"\nlow = 0.5\nhigh = 1.2\n',
     "parameter[5] (actuator_fault.effectiveness[0])", "(0, 1]"),
    ('\n[[parameter]]\npath = "vehicle.inertia_kg_m2"\ndistribution = "uniform"\nrelative = true\nlow = -0.1\n'
     'high = 1.0\n', "parameter[5] (vehicle.inertia_kg_m2)", "(0, inf)"),
    ('\n[[parameter]]\npath = "actuator_fault.effectiveness[1]"\ndistribution = "normal"\nmean = 0.8\nstd = 0.1\n',
     "parameter[5] (actuator_fault.effectiveness[1])", "(0, 1]"),
    ('\n[[parameter]]\npath = "actuator_fault.effectiveness[4]"\ndistribution = "uniform"\nlow = 0.5\nhigh = 0.9\n',
     "parameter[5] (actuator_fault.effectiveness[4])", "must name"),
])
def test_bad_parameters_are_refused_before_any_run(tmp_path, extra, entry, fragment):
    path = write_campaign(tmp_path, extra=extra)
    with pytest.raises(CampaignError) as info:
        load_campaign(path)
    assert info.value.source == str(path) and info.value.field == entry and fragment in str(info.value)


@pytest.mark.parametrize("samples", ["0", "-3", '"ten"', "2.5"])
def test_bad_sample_counts_are_refused(tmp_path, samples):
    path = write_campaign(tmp_path)
    path.write_text(path.read_text().replace("samples = 24", f"samples = {samples}"))
    with pytest.raises(CampaignError) as info:
        load_campaign(path)
    assert info.value.field == "samples" and str(path) in str(info.value)


def test_cli_refuses_bad_input_with_exit_2_and_runs_nothing(tmp_path):
    path = write_campaign(tmp_path, extra='\n[[parameter]]\npath = "vehicle.wingspan_m"\ndistribution = "uniform"\n'
                                          'low = 1.0\nhigh = 2.0\n')
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "campaign", str(path), "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and str(path) in proc.stderr and "vehicle.wingspan_m" in proc.stderr
    assert not out.exists()
    good = write_campaign(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "campaign", str(good), "--samples", "0"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "--samples" in proc.stderr


def test_shipped_envelope_is_valid():
    plan = load_campaign(ROOT / "scenarios" / "campaign_envelope.toml", samples=3)
    assert plan.campaign.samples == 3 and len(plan.columns) == 19


def _campaign_stderr(tmp_path, tty: bool) -> str:
    import pty

    path = write_campaign(tmp_path, samples=10)
    cmd = [sys.executable, "-m", "tiltri.cli", "campaign", str(path), "--out", str(tmp_path / f"o{tty}"),
           "--workers", "1"]
    if not tty:
        return subprocess.run(cmd, capture_output=True, text=True, check=True).stderr
    master, slave = pty.openpty()
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    chunks = []
    while True:
        try:
            data = os.read(master, 4096)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    assert proc.wait() == 0
    os.close(master)
    return b"".join(chunks).decode(errors="replace")


def test_progress_is_a_bar_on_a_terminal_and_log_lines_otherwise(tmp_path):
    plain = _campaign_stderr(tmp_path, tty=False)
    assert "campaign: 20/20 runs" in plain and "runs/s" in plain and "s left" in plain
    assert "\x1b[" not in plain and "━" not in plain
    bar = _campaign_stderr(tmp_path, tty=True)
    assert "━" in bar and "20/20" in bar and "runs/s" in bar


def _parameter(path, **spec) -> str:
    lines = [f'path = "{path}"'] + [f"{k} = {v!r}".replace("'", '"').replace("True", "true") for k, v in spec.items()]
    return "\n[[parameter]]\n" + "\n".join(lines) + "\n"


def _refusal(path) -> CampaignError:
    with pytest.raises(CampaignError) as info:
        load_campaign(path)
    assert info.value.source == str(path)
    return info.value


def test_every_sample_is_validated_before_any_run(tmp_path):
    # the extremes 1 s and 2 s are valid durations; the draws in between are not whole periods
    path = write_campaign(tmp_path, extra=_parameter("simulation.duration_s", distribution="uniform", low=1.0,
                                                     high=2.0))
    err = _refusal(path)
    assert err.field == "sample 0: simulation.duration_s" and 1.0 < err.value < 2.0
    assert "whole number" in err.allowed and "0.001 s" in err.allowed
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "campaign", str(path), "--out", str(out)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith(f"error: {path}: sample 0: simulation.duration_s = ")
    assert not out.exists()


def test_the_first_invalid_sample_is_named(tmp_path):
    # each value is valid alone; only the combination of 2 ms periods with 1.001 s is not
    (tmp_path / "short.toml").write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = 2.0\n')
    path = tmp_path / "pair.toml"
    path.write_text('name = "pair"\nbase = "short.toml"\nsamples = 40\nseed = 3\n'
                    + _parameter("simulation.controller_period_s", distribution="choice", values=[0.001, 0.002])
                    + _parameter("simulation.duration_s", distribution="choice", values=[2.0, 1.001]))
    def draws(i):  # in the order of the file, from the sample's own generator
        rng = np.random.default_rng([3, i])
        return [int(rng.integers(2)), int(rng.integers(2))]

    first_bad = next(i for i in range(40) if draws(i) == [1, 1])
    assert first_bad > 0
    err = _refusal(path)
    assert err.field == f"sample {first_bad}: simulation.duration_s" and err.value == 1.001
    assert "controller periods of 0.002 s" in err.allowed


@pytest.mark.parametrize("path,what", [
    ("actuator_fault.events", "it is an empty list"),
    ("control.anti_windup", "it is a boolean"),
    ("description", "it is a string"),
    ("vehicle", "it is a table"),
    ("command.values_deg", "it is a list of lists"),
    ("command.values_deg[0]", "that element is a list of numbers"),
    ("control.torque_limit_n_m", "it is not set in the base scenario"),
    ("uncertainty.coefficient[0]", "uncertainty.coefficient is a number, not a vector"),
])
def test_a_parameter_must_name_a_number_of_the_scenario(tmp_path, path, what):
    err = _refusal(write_campaign(tmp_path, extra=_parameter(path, distribution="uniform", low=0.5, high=1.0)))
    assert err.field == f"parameter[5] ({path})" and err.value == path
    assert err.allowed.startswith("must name a number or an element of a numeric vector") and err.allowed.endswith(what)


def test_a_list_of_fault_events_cannot_be_sampled(tmp_path):
    path = write_campaign(tmp_path, extra=_parameter("actuator_fault.events", distribution="uniform", low=0.5,
                                                     high=1.0))
    (tmp_path / "short.toml").write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = 2.0\n'
                                         '[[actuator_fault.events]]\ntime_s = 1.0\naxis = "roll"\n'
                                         'effectiveness = 0.5\n')
    assert _refusal(path).allowed.endswith("it is a list of tables")
    # an element of a numeric vector the base scenario sets by default is fine
    (tmp_path / "short.toml").write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = 2.0\n')
    path.write_text(path.read_text().replace('"actuator_fault.events"', '"control.rbf.centers[0]"'))
    assert "control.rbf.centers[0]" in load_campaign(path).columns


def test_parameters_that_would_change_nothing_are_refused(tmp_path):
    path = write_campaign(tmp_path)
    text = path.read_text()
    path.write_text(text[:text.index("[[parameter]]")])
    err = _refusal(path)
    assert err.field == "parameter" and "at least one [[parameter]]" in err.allowed
    # a value sampled twice: the second draw would silently replace the first
    err = _refusal(write_campaign(tmp_path, extra=_parameter("vehicle.inertia_kg_m2[1]", distribution="uniform",
                                                             low=0.1, high=0.3)))
    assert err.field == "parameter[5] (vehicle.inertia_kg_m2[1])"
    assert "parameter[4] (vehicle.inertia_kg_m2)" in err.allowed
    # relative to a base value of 0: every draw gives 0
    err = _refusal(write_campaign(tmp_path, extra=_parameter("disturbance.offset_n_m", distribution="uniform",
                                                             low=0.5, high=2.0, relative=True)))
    assert err.field == "parameter[5] (disturbance.offset_n_m)" and "base value of disturbance.offset_n_m[0] is 0" \
        in err.allowed


@pytest.mark.parametrize("name", ["../../../escaped", "a/b", "/abs", ".", "..", ".hidden", "", "x y", "ok\n", "-x",
                                  "caf\u00e9", "n" * 101])
def test_a_campaign_name_is_one_safe_folder_name(tmp_path, name):
    path = write_campaign(tmp_path)
    path.write_text(path.read_text().replace('name = "test"', f"name = {json.dumps(name)}"))
    err = _refusal(path)
    assert err.field == "name" and err.value == name and "^[A-Za-z0-9][A-Za-z0-9._-]*$" in err.allowed


def test_an_escaping_name_writes_nothing_outside(tmp_path):
    deep = tmp_path / "a" / "b"
    deep.mkdir(parents=True)
    path = write_campaign(tmp_path)
    path.write_text(path.read_text().replace('name = "test"', 'name = "../../../escaped"'))
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "campaign", str(path), "--workers", "1"], cwd=deep,
                          capture_output=True, text=True)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "name = '../../../escaped'" in proc.stderr
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a", "b", "campaign.toml", "short.toml"]
    for good in ("envelope", "Env-2.v1_a", "7"):
        path.write_text(path.read_text().replace(f'name = "../../../escaped"', f'name = "{good}"'))
        assert load_campaign(path).campaign.name == good
        path.write_text(path.read_text().replace(f'name = "{good}"', 'name = "../../../escaped"'))


def test_controllers_are_checked_against_the_core_registry(tmp_path):
    from tiltri.controllers import CORE_CONTROLLERS

    path = write_campaign(tmp_path)
    path.write_text(path.read_text().replace('controllers = ["rastc", "smc"]', 'controllers = ["rastc", "lqr"]'))
    err = _refusal(path)
    assert err.field == "controllers[1]" and err.value == "lqr"
    assert err.allowed.endswith(f"(allowed: {', '.join(CORE_CONTROLLERS)})")
    path.write_text(path.read_text().replace('["rastc", "lqr"]', '["smc", "rastc", "smc"]'))
    err = _refusal(path)
    assert err.field == "controllers" and "smc" in err.allowed and "once" in err.allowed
    path.write_text(path.read_text().replace('["smc", "rastc", "smc"]', json.dumps(list(CORE_CONTROLLERS))))
    assert load_campaign(path).campaign.controllers == CORE_CONTROLLERS


def _truncated(tmp_path, mean, std, low=None, high=None, samples=60):
    (tmp_path / "short.toml").write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = 2.0\n')
    bounds = {k: v for k, v in (("low", low), ("high", high)) if v is not None}
    path = tmp_path / "tn.toml"
    path.write_text(f'name = "tn"\nbase = "short.toml"\nsamples = {samples}\nseed = 11\n'
                    + _parameter("uncertainty.coefficient", distribution="normal", mean=mean, std=std, **bounds))
    return path


def test_a_truncated_normal_window_must_hold_some_probability(tmp_path):
    err = _refusal(_truncated(tmp_path, 0.0, 1.0, 12.0, 13.0))  # drawn by rejection, this never ended
    assert err.field == "parameter[0] (uncertainty.coefficient)" and err.value == (12.0, 13.0)
    assert "probability 1.78e-33" in err.allowed and "at least 1e-12" in err.allowed
    err = _refusal(_truncated(tmp_path, 0.0, 1.0, low=7.1))
    assert "probability 6.24e-13" in err.allowed
    plan = load_campaign(_truncated(tmp_path, 0.0, 1.0, low=7.0, samples=500))  # 1.28e-12: drawn at once
    x = np.array([plan.sample(i)[0]["uncertainty.coefficient"] for i in range(500)])
    assert x.min() >= 7.0 and np.median(x) < 7.2 and x.max() < 9.0


def test_a_truncated_normal_is_drawn_by_inverse_cdf_of_one_uniform(tmp_path):
    from scipy.stats import truncnorm

    # the shipped envelope's window first, then narrow and far-tail ones
    for mean, std, low, high in [(2.0, 0.5, 0.0, 4.0), (2.0, 0.5, 1.5, 2.5), (0.0, 1.0, None, -3.0),
                                 (1.0, 2.0, 1.0, None), (0.0, 1.0, 0.5, 0.5 + 1e-6), (0.0, 1.0, 6.0, None),
                                 (0.0, 1.0, -7.0, -6.5)]:
        plan = load_campaign(_truncated(tmp_path, mean, std, low, high))
        a = -np.inf if low is None else (low - mean) / std
        b = np.inf if high is None else (high - mean) / std
        for i in range(60):
            u = np.random.default_rng([11, i]).random() or 2.0**-53
            want = float(truncnorm.ppf(u, a, b, loc=mean, scale=std))
            got = plan.sample(i)[0]["uncertainty.coefficient"]
            assert got == pytest.approx(want, rel=1e-9, abs=1e-12), (mean, std, low, high, i)
            assert (low is None or got >= low) and (high is None or got <= high)


@pytest.mark.parametrize("key,value", [("mean", "nan"), ("std", "inf"), ("high", "inf"), ("low", "-inf")])
def test_distribution_numbers_must_be_finite(tmp_path, key, value):
    spec = {"mean": "2.0", "std": "0.5", "low": "0.0", "high": "4.0"} | {key: value}
    extra = '\n[[parameter]]\npath = "control.rbf.width"\ndistribution = "normal"\n' + \
        "".join(f"{k} = {v}\n" for k, v in spec.items())
    err = _refusal(write_campaign(tmp_path, extra=extra))
    assert err.field == f"parameter[5].{key}" and "finite" in err.allowed


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the workers must be forked with the patch")
def test_an_error_in_a_worker_reaches_the_driver_whole(tmp_path, monkeypatch):
    import pickle

    import tiltri.campaign.runner as runner
    from tiltri.scenario import ScenarioError

    err = CampaignError("c.toml", "sample 3: x", 1.5, "must be small")
    back = pickle.loads(pickle.dumps(err))
    assert (back.source, back.field, back.value, back.allowed, str(back)) == \
        (err.source, err.field, err.value, err.allowed, str(err))
    real = runner.run_metrics

    def rejecting(scenario, name):  # a run-time refusal, as the core's parameter check gives
        if scenario.name == "test#13":
            raise ScenarioError(scenario.source, "control.smc.switching_gain_rad_s2", (1.0, 1.0, 1.0), "rejected")
        return real(scenario, name)

    real_many = runner.run_metrics_many

    def rejecting_many(scenarios, name):  # the batch engine's setup refuses the same sample
        if any(s.name == "test#13" for s in scenarios):
            raise ScenarioError(scenarios[0].source, "control.smc.switching_gain_rad_s2", (1.0, 1.0, 1.0), "rejected")
        return real_many(scenarios, name)

    monkeypatch.setattr(runner, "run_metrics", rejecting)  # run_chunk's; the forked workers inherit it
    monkeypatch.setattr(runner, "run_metrics_many", rejecting_many)
    plan = load_campaign(write_campaign(tmp_path, samples=20, chunk=2, duration=0.5))
    with pytest.raises(CampaignError) as info:
        run_campaign(plan, tmp_path / "out", workers=2, progress=False)
    assert info.value.source == str(tmp_path / "campaign.toml")
    assert info.value.field == "sample 13: control.smc.switching_gain_rad_s2"
    assert info.value.allowed == "rejected (rastc)"


def test_a_results_folder_of_other_metric_columns_is_refused_not_mixed(tmp_path):
    path = write_campaign(tmp_path, samples=4, chunk=2, duration=0.5)
    out = tmp_path / "out"
    run_campaign(load_campaign(path), out, workers=1, progress=False)
    manifest = json.loads((out / "manifest.json").read_text())
    manifest["metrics"] = manifest["metrics"][:6]  # as written before the response metrics existed
    (out / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(CampaignError, match="other metric columns"):
        run_campaign(load_campaign(path), out, workers=1, progress=False)
    del manifest["metrics"]
    (out / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(CampaignError, match="other metric columns"):
        run_campaign(load_campaign(path), out, workers=1, progress=False)


def test_an_unreachable_scheduler_is_one_line_and_exit_2_within_10_s(tmp_path):
    import subprocess
    import sys
    import time

    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "campaign",
                           str(PAPER.parent / "campaign_envelope.toml"), "--samples", "4", "--out", str(tmp_path / "c"),
                           "--scheduler", "tcp://127.0.0.1:1"], capture_output=True, text=True)
    assert time.monotonic() - start < 10
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    lines = [line for line in proc.stderr.splitlines() if not line.startswith("campaign: ")]  # progress aside
    assert len(lines) == 1 and "--scheduler = 'tcp://127.0.0.1:1': no Dask scheduler answered" in lines[0]


def test_a_write_that_fails_mid_campaign_exits_74_and_the_campaign_resumes_whole(tmp_path, monkeypatch, capsys):
    """A full disk (an injected ENOSPC on the third chunk's rename): one line naming the file, exit 74,
    no chunk under a final name half-written; run again, the campaign completes to the same result."""
    import errno
    import os

    from tiltri import cli

    path = write_campaign(tmp_path, samples=8, chunk=2, duration=0.5)
    real_replace = os.replace

    def full(src, dst, *a, **k):
        if str(dst).endswith("chunk-000002.parquet"):
            raise OSError(errno.ENOSPC, "No space left on device", str(dst))
        return real_replace(src, dst, *a, **k)

    out = tmp_path / "out"
    monkeypatch.setattr(os, "replace", full)
    code = cli.main(["campaign", str(path), "--out", str(out), "--workers", "1"])
    err = capsys.readouterr().err
    assert code == 74, err
    lines = [line for line in err.splitlines() if not line.startswith("campaign: ")]
    assert len(lines) == 1 and "chunk-000002.parquet" in lines[0] and "No space left on device" in lines[0]
    assert "run the same command again to resume" in lines[0]
    assert not (out / "results" / "chunk-000002.parquet").exists()
    assert not [p for p in (out / "results").iterdir() if p.name.startswith(".")]  # no temporary left
    monkeypatch.setattr(os, "replace", real_replace)
    assert cli.main(["campaign", str(path), "--out", str(out), "--workers", "1"]) == 0
    clean = tmp_path / "clean"
    assert cli.main(["campaign", str(path), "--out", str(clean), "--workers", "1"]) == 0
    assert (out / "summary.csv").read_bytes() == (clean / "summary.csv").read_bytes()
