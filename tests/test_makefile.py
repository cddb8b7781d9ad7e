"""The Makefile's set-up: a Debian package a target lacks is installed as root, or named."""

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
