"""The Makefile's set-up: a Debian package a target lacks is installed as root, or named; `make contest`
keeps what docs/contest.md quotes."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
def test_without_root_a_missing_package_is_named_not_an_apt_error(tmp_path):
    shim = tmp_path / "bin"
    shim.mkdir()
    (shim / "id").write_text("#!/bin/sh\necho 1000\n")  # as a user without root
    (shim / "id").chmod(0o755)
    env = {**os.environ, "PATH": f"{shim}:{os.environ['PATH']}"}
    proc = subprocess.run(["make", "--no-print-directory", "-C", str(ROOT), "browser",
                           f"CHROMIUM={tmp_path / 'none'}"], capture_output=True, text=True, env=env)
    assert proc.returncode != 0
    assert ("make browser: needs the Debian packages chromium chromium-driver; install them "
            "(apt-get install chromium chromium-driver, as root) and run it again") in proc.stderr
    assert "apt-get update" not in proc.stdout + proc.stderr and "E: " not in proc.stderr


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
def test_a_target_whose_packages_are_there_installs_nothing(tmp_path):
    if not (Path("/usr/bin/chromium").exists() and Path("/usr/bin/chromedriver").exists()):
        pytest.skip("chromium is not installed here")
    shim = tmp_path / "bin"
    shim.mkdir()
    (shim / "apt-get").write_text("#!/bin/sh\necho apt-get was called >&2\nexit 9\n")
    (shim / "apt-get").chmod(0o755)
    env = {**os.environ, "PATH": f"{shim}:{os.environ['PATH']}"}
    proc = subprocess.run(["make", "--no-print-directory", "-C", str(ROOT), "browser"], capture_output=True, text=True,
                          env=env)
    assert proc.returncode == 0 and "apt-get was called" not in proc.stderr


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
def test_make_contest_keeps_what_the_docs_quote_in_docs_data(tmp_path):
    """`make contest` ends by replacing docs/data/contest/NAME with the leaderboard, the tuning and
    the per-run test results of each contest (tests/test_doc_numbers.py reads them), and nothing else."""
    venv, out, data = tmp_path / "venv", tmp_path / "out", tmp_path / "data"
    (venv / "bin").mkdir(parents=True)
    (venv / "bin" / "tiltri").write_text(  # a contest writes what the real one does, in name
        '#!/bin/sh\nif [ "$1" = contest ]; then d=$4; mkdir -p $d/results; for f in leaderboard.csv leaderboard.md '
        'tuned.json contest.json fig_contest_box.png results/chunk-000000.parquet results/chunk-000001.parquet; '
        'do echo "$2" > $d/$f; done; fi\n')
    (venv / "bin" / "tiltri").chmod(0o755)
    stale = data / "contest_paper" / "results" / "chunk-000009.parquet"  # of an earlier, larger test set
    stale.parent.mkdir(parents=True)
    stale.write_text("old\n")
    proc = subprocess.run(["make", "--no-print-directory", "-C", str(ROOT), "-o", str(venv / ".tiltri-installed"),
                           "contest", f"VENV={venv}", f"CONTEST_OUT={out}", f"CONTEST_DATA={data}"],
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    for name in ("contest_paper", "contest_vehicle"):
        kept = sorted(str(p.relative_to(data / name)) for p in (data / name).rglob("*") if p.is_file())
        assert kept == ["leaderboard.csv", "results/chunk-000000.parquet", "results/chunk-000001.parquet",
                        "tuned.json"], (name, kept)
        assert (data / name / "tuned.json").read_text() == f"scenarios/{name}.toml\n"
