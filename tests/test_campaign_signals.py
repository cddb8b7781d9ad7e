"""Campaigns under signals, on a real process tree: no worker outlives its driver, and Ctrl-C
stops cleanly with the command that resumes."""

from __future__ import annotations

import os
import re
import shlex
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from tiltri.campaign import read_results

from helpers import PAPER, sigint_default

pytestmark = pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="reads the process tree from /proc")

SAMPLES = 300


def _campaign(folder: Path) -> Path:
    (folder / "short.toml").write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = 1.0\n')
    path = folder / "campaign.toml"
    path.write_text(textwrap.dedent(f"""\
        name = "signals"
        base = "short.toml"
        controllers = ["rastc", "smc"]
        samples = {SAMPLES}
        seed = 5
        chunk_size = 5

        [[parameter]]
        path = "actuator_fault.effectiveness"
        distribution = "uniform"
        low = 0.5
        high = 1.0
        """))
    return path


def _children(pid: int) -> set[int]:
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            found |= {int(c) for c in (task / "children").read_text().split()}
        except OSError:
            pass
    return found


def _running(pid: int) -> bool:
    """Alive and not a zombie (an orphan that nobody reaps stays a zombie, but runs nothing)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2] not in "ZXx"


def _wait_gone(pids: set[int], within: float) -> set[int]:
    deadline = time.monotonic() + within
    while time.monotonic() < deadline and any(map(_running, pids)):
        time.sleep(0.01)
    return {p for p in pids if _running(p)}


def _chunks(out: Path) -> int:
    return len(list((out / "results").glob("chunk-*.parquet")))


@pytest.fixture
def leftovers():
    """Pids to SIGKILL at the end whatever happened, so that a failing test leaves no orphan."""
    pids: set[int] = set()
    yield pids
    for pid in pids:
        if _running(pid):
            os.kill(pid, signal.SIGKILL)


def _start(tmp_path: Path, leftovers: set[int]):
    """The driver with two workers, once both exist and chunks are being written."""
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "tiltri.cli", "campaign", str(_campaign(tmp_path)), "--out", str(out),
           "--workers", "2"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=sigint_default)
    deadline = time.monotonic() + 60
    workers: set[int] = set()
    while time.monotonic() < deadline and proc.poll() is None:
        workers = _children(proc.pid)
        leftovers |= workers
        if len(workers) >= 2 and _chunks(out) >= 1:
            break
        time.sleep(0.005)
    assert proc.poll() is None and len(workers) >= 2 and 1 <= _chunks(out) < SAMPLES // 5, \
        "the signal must land while workers run and chunks are being written"
    return proc, cmd, out, workers


def _reap(proc) -> str:
    try:
        return proc.communicate(timeout=30)[1]
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


def test_sigkill_of_the_driver_ends_its_workers_within_2_s(tmp_path, leftovers):
    proc, _, _, workers = _start(tmp_path, leftovers)
    os.kill(proc.pid, signal.SIGKILL)  # the driver alone: its workers are orphaned
    assert not _wait_gone(workers, 2.0)
    _reap(proc)
    assert proc.returncode == -signal.SIGKILL


def test_sigterm_of_the_driver_ends_its_workers_within_2_s(tmp_path, leftovers):
    proc, _, out, workers = _start(tmp_path, leftovers)
    os.kill(proc.pid, signal.SIGTERM)
    assert not _wait_gone(workers, 2.0)
    err = _reap(proc)
    assert proc.returncode == 143 and "Traceback" not in err
    assert re.search(r"^interrupted: \d+ of 300 samples saved in .*; resume with: ", err, re.M)


def test_ctrl_c_exits_130_with_the_command_that_resumes(tmp_path, leftovers):
    proc, cmd, out, workers = _start(tmp_path, leftovers)
    os.killpg(proc.pid, signal.SIGINT)  # as a terminal sends it: to the whole process group
    assert not _wait_gone(workers, 2.0)
    err = _reap(proc)
    assert proc.returncode == 130 and "Traceback" not in err and "KeyboardInterrupt" not in err
    lines = [line for line in err.splitlines() if not line.startswith("campaign: ")]  # progress lines aside
    assert len(lines) == 1, err
    m = re.fullmatch(r"interrupted: (\d+) of 300 samples saved in (.+)/results; resume with: (.+)", lines[0])
    assert m and m[2] == str(out)
    assert int(m[1]) == 5 * _chunks(out) and 0 < int(m[1]) < SAMPLES
    assert shlex.split(m[3]) == cmd  # the same command line
    assert subprocess.run(shlex.split(m[3]), capture_output=True).returncode == 0
    keys = [(r["sample"], r["controller"]) for r in read_results(out).to_pylist()]
    assert keys == [(i, c) for i in range(SAMPLES) for c in ("rastc", "smc")]


def test_the_parent_watch_alone_ends_an_orphan(tmp_path, leftovers):
    # the fallback where the kernel offers no parent-death signal: a thread watching the parent pid
    script = textwrap.dedent("""\
        import os, sys, time
        from tiltri.campaign.engine import _die_with
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:
            _die_with(parent, pdeathsig=False)
            time.sleep(60)
            os._exit(0)
        print(pid, flush=True)
        time.sleep(60)
        """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        child = int(proc.stdout.readline())
        leftovers.add(child)
        time.sleep(0.3)  # the watch is running
        assert _running(child)
        os.kill(proc.pid, signal.SIGKILL)
        assert not _wait_gone({child}, 2.0)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stdout.close()
