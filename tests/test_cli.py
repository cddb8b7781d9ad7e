"""The tiltri command: outputs, JSON, and exit codes 0 / 2 / 3."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys

import pytest

import tiltri as tiltri_api
from tiltri._version import __version__
from tiltri.metrics import RESPONSE_METRIC_NAMES

from helpers import PAPER, sigint_default


def tiltri(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "tiltri.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd)


@pytest.fixture(scope="module")
def paper_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    proc = tiltri("paper", "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_paper_writes_table_and_figures(paper_out):
    out, proc = paper_out
    rows = list(csv.DictReader((out / "table1.csv").open()))
    assert [r["controller"] for r in rows] == ["rastc", "rastc_nocuc", "smc"]
    assert list(rows[0]) == ["controller", "ise_rad2s", "ise_deg2s", "iae", "itae", "energy", "chattering"]
    assert float(rows[0]["ise_rad2s"]) == pytest.approx(2.142277e-3, rel=1e-5)
    assert "| rastc |" in (out / "table1.md").read_text()
    for stem in ("fig03_roll", "fig04_pitch", "fig05_yaw", "fig06_torque", "fig07_nn_weights", "fig08_r_zeta",
                 "fig09_st_gains"):
        for ext, magic in (("png", b"\x89PNG"), ("pdf", b"%PDF")):
            assert (out / f"{stem}.{ext}").read_bytes()[:4] == magic, stem
    assert "rastc" in proc.stdout and "0.0021423" in proc.stdout
    assert not list(out.glob(".*tmp*")), "no temporary files left behind"


def test_run_json_has_the_table_columns_and_status():
    proc = tiltri("run", PAPER, "--controller", "smc", "--json")
    assert proc.returncode == 0, proc.stderr
    record = json.loads(proc.stdout)
    assert set(record) == {"status", "scenario", "controller", "precision", "metrics"}
    assert (record["status"], record["scenario"], record["controller"]) == ("completed", str(PAPER), "smc")
    assert set(record["metrics"]) == {"ise_rad2s", "ise_deg2s", "iae", "itae", "energy", "chattering",
                                      *RESPONSE_METRIC_NAMES, "fault_onsets_s", "recovery_times_s"}
    assert record["metrics"]["ise_rad2s"] == pytest.approx(2.474368e-3, rel=1e-5)


def test_run_float32_on_the_command_line_is_the_single_precision_law():
    f64 = json.loads(tiltri("run", PAPER, "--json").stdout)
    proc = tiltri("run", PAPER, "--precision", "float32", "--json")
    assert proc.returncode == 0, proc.stderr
    f32 = json.loads(proc.stdout)
    assert f32["precision"] == "float32" and f32["status"] == "completed"
    ise32, ise64 = f32["metrics"]["ise_rad2s"], f64["metrics"]["ise_rad2s"]
    assert ise32 != ise64 and ise32 == pytest.approx(ise64, rel=1e-5)  # docs/embedded.md: within 1e-5


@pytest.mark.parametrize("old,new,field", [
    ("effectiveness = [0.9, 0.9, 0.9]", "effectiveness = [0.0, 0.9, 0.9]", "actuator_fault.effectiveness[0]"),
    ("inertia_kg_m2 = [0.1, 0.2, 0.1]", "inertia_kg_m2 = [-0.1, 0.2, 0.1]", "vehicle.inertia_kg_m2[0]"),
    ("width = 1.0", "width = 1.0\ncolour = 'red'", "control.rbf.colour"),
    ("[vehicle]", "[vehicle", "<toml>"),
])
def test_bad_input_exits_2_and_names_the_field(tmp_path, old, new, field):
    bad = tmp_path / "bad.toml"
    bad.write_text(PAPER.read_text().replace(old, new, 1))
    proc = tiltri("run", bad, "--controller", "rastc")
    assert proc.returncode == 2
    assert str(bad) in proc.stderr and field in proc.stderr


def test_divergence_exits_3_with_time_and_state(tmp_path):
    # a 2000 N m/rad time-varying uncertainty overwhelms the law within the run
    bad = tmp_path / "wild.toml"
    bad.write_text(PAPER.read_text().replace("coefficient = 2.0", "coefficient = 2000.0", 1))
    proc = tiltri("run", bad, "--controller", "smc", "--json")
    assert proc.returncode == 3, proc.stdout + proc.stderr
    record = json.loads(proc.stdout)
    assert record["status"] == "diverged" and record["metrics"] is None and record["controller"] == "smc"
    # it stops at the attitude envelope (|pitch| = 89 deg), with the last state inside it, long before
    # the Euler kinematics' singularity would overflow the state
    assert record["reason"].startswith("attitude left its envelope") and 0 < record["t_stop"] < 20
    assert record["nonfinite"] == [] and "in the step from t = " in record["message"]
    assert "diverged" in proc.stderr and "t = " in proc.stderr and "theta=" in proc.stderr
    theta = float(proc.stderr.split("theta=")[1].split(",")[0])
    assert abs(theta) < math.radians(89.0)
    assert "yaw_rate=" in proc.stderr and " r=" not in proc.stderr  # r is the dynamic signal's name


def test_unknown_controller_is_a_usage_error():
    assert tiltri("run", PAPER, "--controller", "lqr").returncode == 2


@pytest.fixture(scope="module")
def cases_out(tmp_path_factory):
    out = tmp_path_factory.mktemp("cases")
    proc = tiltri("cases", "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out


def test_cases_table2_and_figures(cases_out):
    tmp_path = cases_out
    rows = list(csv.DictReader((tmp_path / "table2.csv").open()))
    assert list(rows[0]) == ["case", "controller", "ise_rad2s", "ise_deg2s", "iae", "itae", "energy", "chattering"]
    assert [(r["case"], r["controller"]) for r in rows] == [
        (c, k) for c in ("case1", "case2", "case3") for k in ("rastc", "rastc_nocuc", "smc")]
    ise = {(r["case"], r["controller"]): float(r["ise_rad2s"]) for r in rows}
    # the angles oscillate more as the case grows (Figs 10-12), and RASTC stays the best law
    assert ise["case1", "rastc"] < ise["case2", "rastc"] < ise["case3", "rastc"]
    for case in ("case1", "case2", "case3"):
        assert ise[case, "rastc"] == min(ise[case, k] for k in ("rastc", "rastc_nocuc", "smc"))
    assert ise["case1", "rastc"] == pytest.approx(2.142277e-3, rel=1e-5)  # case 1 is the paper scenario
    for stem in ("fig10_roll_cases", "fig11_pitch_cases", "fig12_yaw_cases", "fig13_cases_laws"):
        assert (tmp_path / f"{stem}.png").read_bytes()[:4] == b"\x89PNG"
        assert (tmp_path / f"{stem}.pdf").read_bytes()[:4] == b"%PDF"


def test_run_on_the_vehicle_reports_its_vehicle_metrics():
    proc = tiltri("run", PAPER.parent / "vehicle_rotor_fault.toml", "--controller", "rastc_nocuc", "--json")
    assert proc.returncode == 0, proc.stderr
    record = json.loads(proc.stdout)
    vm = record["vehicle_metrics"]
    assert set(vm) == {"saturated_fraction", "alloc_error_max_n_m", "altitude_lost_m", "crashed", "energy_wh",
                       "voltage_min_v"}
    assert vm["energy_wh"] is None and vm["voltage_min_v"] is None  # no battery: NaN, written as null
    assert vm["crashed"] is False and 0.4 < vm["altitude_lost_m"] < 0.8 and vm["alloc_error_max_n_m"] < 1e-9
    assert record["metrics"]["ise_deg2s"] == pytest.approx(15.18, abs=0.01)  # Table 3's row
    assert "vehicle_metrics" not in json.loads(tiltri("run", PAPER, "--json").stdout)


def test_paper_writes_the_response_companion_table(paper_out, paper_runs):
    out, proc = paper_out
    rows = list(csv.DictReader((out / "table1_response.csv").open()))
    assert list(rows[0]) == ["controller", *RESPONSE_METRIC_NAMES]
    assert [r["controller"] for r in rows] == ["rastc", "rastc_nocuc", "smc"]
    for row in rows:
        m = paper_runs[row["controller"]].metrics
        for name in RESPONSE_METRIC_NAMES:
            assert float(row[name]) == pytest.approx(getattr(m, name), rel=1e-9, nan_ok=True), name
        # the per-axis ISE add up to Table 1's
        assert sum(float(row[f"ise_{a}_deg2s"]) for a in ("roll", "pitch", "yaw")) == pytest.approx(m.ise_deg2s)
    assert rows[0]["recovery_s"] == "nan"  # no fault onset in the paper scenario
    md = (out / "table1_response.md").read_text()
    assert "| overshoot roll [%] |" in md and "| rastc |" in md
    assert "table1_response.csv" in proc.stdout


def test_cases_write_the_response_companion_table(cases_out):
    rows = list(csv.DictReader((cases_out / "table2_response.csv").open()))
    assert list(rows[0]) == ["case", "controller", *RESPONSE_METRIC_NAMES]
    assert [(r["case"], r["controller"]) for r in rows] == [
        (c, k) for c in ("case1", "case2", "case3") for k in ("rastc", "rastc_nocuc", "smc")]
    for row in rows[3:6]:  # case 2, against its runs here
        m = tiltri_api.simulate(PAPER.parent / "case2.toml", row["controller"]).metrics
        assert float(row["settling_pitch_s"]) == pytest.approx(m.settling_pitch_s, nan_ok=True)
        assert float(row["overshoot_max_pct"]) == pytest.approx(m.overshoot_max_pct) and m.overshoot_max_pct > 0


def test_run_json_carries_the_recovery_after_each_fault_onset():
    proc = tiltri("run", PAPER.parent / "vehicle_rotor_fault.toml", "--controller", "rastc_nocuc", "--json")
    assert proc.returncode == 0, proc.stderr
    m = json.loads(proc.stdout)["metrics"]
    assert m["fault_onsets_s"] == [12.0] and len(m["recovery_times_s"]) == 1
    assert m["recovery_s"] == m["recovery_times_s"][0] == pytest.approx(4.85, abs=2e-3)
    text = tiltri("run", PAPER.parent / "vehicle_rotor_fault.toml", "--controller", "rastc_nocuc").stdout
    assert "recovery after each fault onset: 12 s: 4.85 s" in text and "2 % settling" in text


def test_version_prints_the_package_version():
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "--version"], capture_output=True, text=True)
    assert proc.returncode == 0 and proc.stdout.strip() == f"tiltri {__version__}", proc.stdout + proc.stderr


# ---- outputs that cannot be written: refused before any simulation, one line, exit 2 -------------

ROOT = PAPER.parents[1]


@pytest.mark.parametrize("args, option", [
    (["run", str(PAPER), "--save", "/proc/x.parquet"], "--save"),
    (["paper", "--out", "/proc/x"], "--out"),
    (["cases", "--out", "/proc/x"], "--out"),
    (["vehicle", "--out", "/proc/x"], "--out"),
    (["sensing", "--out", "/proc/x"], "--out"),
    (["campaign", str(ROOT / "scenarios" / "campaign_envelope.toml"), "--out", "/proc/x"], "--out"),
    (["tune", str(ROOT / "scenarios" / "contest_paper.toml"), "--out", "/proc/x"], "--out"),
    (["contest", str(ROOT / "scenarios" / "contest_paper.toml"), "--out", "/proc/x"], "--out"),
    (["report", str(ROOT / "docs"), "--output", "/proc/x.html"], "--output"),
])
def test_an_output_that_cannot_be_written_is_refused_before_any_run(args, option):
    import time

    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", *args], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stderr.strip().splitlines() == [f"error: tiltri {args[0]}: {option} = '{args[args.index(option) + 1]}':"
                                                " cannot be written (No such file or directory)"]
    assert time.monotonic() - start < 20  # a study, a campaign or a contest would take far longer


def test_an_out_that_is_a_file_and_an_output_that_is_a_folder_are_refused(tmp_path):
    f = tmp_path / "a_file"
    f.write_text("x")
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "paper", "--out", str(f)], capture_output=True, text=True)
    assert proc.returncode == 2 and "names a file, not a folder" in proc.stderr and f.read_text() == "x"
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "report", str(tmp_path), "--output", str(tmp_path)],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "names a folder, not a file" in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]  # the probes leave nothing behind


def test_a_save_that_fails_during_the_run_exits_74_with_one_json_object(tmp_path, monkeypatch, capsys):
    import errno

    from tiltri import cli, export

    def full(*a, **k):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(export, "save_result", full)
    code = cli.main(["run", str(PAPER), "--controller", "smc", "--save", str(tmp_path / "r.parquet"), "--json"])
    out, err = capsys.readouterr()
    assert code == 74 and "No space left on device" in err and len(err.strip().splitlines()) == 1
    record = json.loads(out)
    assert record["status"] == "error" and record["error"]["field"] == "--save" and "saved" not in record
    assert not list(tmp_path.iterdir())


def test_ctrl_c_during_a_study_exits_130_and_leaves_it_incomplete(tmp_path):
    """An interrupted study has no manifest (an earlier run's is removed first), so the report calls it
    incomplete instead of showing its partial tables as a result."""
    import os
    import signal
    import time

    out = tmp_path / "paper"
    out.mkdir()
    (out / "manifest.json").write_text('{"study": "paper"}\n')  # an earlier, complete run
    (out / "table1.csv").write_text("controller,ise_rad2s\nrastc,1\n")
    proc = subprocess.Popen([sys.executable, "-m", "tiltri.cli", "paper", "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True, preexec_fn=sigint_default)
    deadline = time.monotonic() + 60
    while (out / "manifest.json").exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    time.sleep(0.5)  # the runs are under way
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert "interrupted: tiltri paper stopped before it finished" in err
    assert not (out / "manifest.json").exists()
    rep = subprocess.run([sys.executable, "-m", "tiltri.cli", "report", str(out), "--output", str(tmp_path / "r.html")],
                         capture_output=True, text=True)
    assert rep.returncode == 2 and "an incomplete study" in rep.stderr and not (tmp_path / "r.html").exists()


def test_a_corrupt_series_file_is_named_by_the_report(tmp_path, paper_out):
    import shutil

    out = tmp_path / "paper"
    shutil.copytree(paper_out[0], out)  # `tiltri paper`'s folder, one of its series then spoilt
    bad = sorted((out / "series").glob("*.parquet"))[0]
    bad.write_bytes(b"not parquet")
    rep = subprocess.run([sys.executable, "-m", "tiltri.cli", "report", str(out), "--output", str(tmp_path / "r.html")],
                         capture_output=True, text=True)
    assert rep.returncode == 2 and "Traceback" not in rep.stderr
    assert rep.stderr.strip() == f"error: {bad}: cannot be read as Parquet (Parquet magic bytes not found in footer. " \
        "Either the file is corrupted or this is not a parquet file.)"


def test_a_full_disk_during_a_study_exits_74_naming_the_file_and_leaves_no_partial_file(tmp_path, monkeypatch,
                                                                                         capsys):
    import errno
    import os

    from tiltri import cli

    real_replace = os.replace

    def full(src, dst, *a, **k):
        if str(dst).endswith("table1.md"):
            raise OSError(errno.ENOSPC, "No space left on device", str(dst))
        return real_replace(src, dst, *a, **k)

    monkeypatch.setattr(os, "replace", full)
    out = tmp_path / "paper"
    assert cli.main(["paper", "--out", str(out), "--no-series"]) == 74
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"error: tiltri paper: cannot write {out / 'table1.md'} (No space left on device); "
                   "no file is left half-written"]
    assert not (out / "table1.md").exists() and not (out / "manifest.json").exists()
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]
