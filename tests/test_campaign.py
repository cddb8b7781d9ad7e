"""Campaigns: validation before any run, determinism, resume after SIGKILL, a real Dask cluster."""

from __future__ import annotations

import os
import signal
import socket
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
    t = read_results(out)
    return t.to_pylist()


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
    assert summary[0] == "controller,runs,success_rate,ise_median_rad2s,ise_p95_rad2s,ise_worst_rad2s,chattering_median"
    assert summary[1].startswith("rastc,24,1,") and summary[2].startswith("smc,24,1,")
    for stem in ("ise_cdf", "ise_vs_min_effectiveness"):
        assert (a / "out" / f"{stem}.png").exists() and (a / "out" / f"{stem}.pdf").exists()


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


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_real_dask_cluster_gives_the_local_results(tmp_path):
    from distributed import Client

    path = write_campaign(tmp_path, samples=20, chunk=4)
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                               "--port", str(port), "--no-dashboard"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(2):
            procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", addr, "--nthreads", "1",
                                           "--nworkers", "1", "--no-dashboard", "--host", "127.0.0.1"], env=env,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with Client(addr, timeout="60s") as client:
            client.wait_for_workers(2, timeout=120)
            assert len(client.scheduler_info()["workers"]) == 2
        run_campaign(load_campaign(path), tmp_path / "dask", scheduler=addr, progress=False)
        run_campaign(load_campaign(path), tmp_path / "local", workers=1, progress=False)
        assert rows(tmp_path / "dask") == rows(tmp_path / "local")
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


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
