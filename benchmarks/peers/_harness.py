"""What both sides of benchmarks/peers share: an engine row and how it is timed. Standard library
only, so that the crazyflow side (its own virtual environment) and the tiltri side (the project's)
import the same code.

An engine is one way of advancing W worlds: ``make(W)`` builds the W worlds and does whatever
warm-up the engine needs (loading a library, JIT compilation), untimed, and returns ``run``;
``run()`` advances every one of the W worlds through one run and returns the world-steps it took
(a world-step: one world advanced by one 1 ms step, its controller included). ``measure`` times
``run`` ``repeats`` times, by the process's CPU time (every thread of it) and by wall time, and
reports world-steps per second: the median with min and max of the repetitions. A ``run`` may
carry ``run.verify(n)``, called after each timed run, outside the timing, which checks what the
run left (statuses, finite states) and returns the world-steps actually taken, and a dict
``run.info`` that it fills; the info is reported beside the figures.
"""

from __future__ import annotations

import json
import os
import statistics
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable


@dataclass(frozen=True)
class Engine:
    name: str  #: the row's name
    model: str  #: what one world is
    how: str  #: how the W worlds are advanced
    make: Callable[[int], Callable[[], int]]  #: W -> run (set up and warmed, untimed); run() -> world-steps


def schedstat() -> dict[int, tuple[int, int]]:
    """Per thread of this process: ns on a CPU and ns ready but waiting for one (Linux schedstat)."""
    out = {}
    try:
        tasks = list(Path("/proc/self/task").iterdir())
    except OSError:
        return out
    for task in tasks:
        try:
            on, wait = (task / "schedstat").read_text().split()[:2]
            out[int(task.name)] = (int(on), int(wait))
        except (OSError, ValueError):
            pass
    return out


def threads_between(s0: dict, s1: dict) -> dict:
    """What the threads did between two ``schedstat()`` readings: how many took at least 5 % of
    the process's CPU time, the largest share, and their run-queue wait (ready, no CPU free)."""
    per = [((s1[i][0] - s0.get(i, (0, 0))[0]) * 1e-9, (s1[i][1] - s0.get(i, (0, 0))[1]) * 1e-9) for i in s1]
    on = sum(x for x, _ in per)
    return {"threads_on_cpu": sum(1 for x, _ in per if x >= 0.05 * on),
            "top_thread_share": max((x for x, _ in per), default=0.0) / on if on > 0 else float("nan"),
            "runqueue_wait_s": sum(y for _, y in per)}


def _spread(xs: list[float]) -> dict:
    return {"median": statistics.median(xs), "min": min(xs), "max": max(xs)}


def measure(engine: Engine, worlds: int, repeats: int) -> dict:
    """``repeats`` timed runs of ``engine`` on ``worlds`` worlds, after its untimed set-up."""
    t0 = time.perf_counter()
    run = engine.make(worlds)
    setup = time.perf_counter() - t0
    steps, cpu, wall = [], [], []
    s0 = schedstat()
    for _ in range(repeats):
        c0, w0 = time.process_time(), time.perf_counter()
        n = run()
        c1, w1 = time.process_time(), time.perf_counter()
        verify = getattr(run, "verify", None)
        if verify is not None:
            n = verify(n)
        steps.append(n)
        cpu.append(c1 - c0)
        wall.append(w1 - w0)
    threads = threads_between(s0, schedstat())  # over the repetitions (and their checks)
    return {
        "engine": engine.name, "model": engine.model, "how": engine.how, "worlds": worlds, "repeats": repeats,
        "world_steps": steps[0] if len(set(steps)) == 1 else steps,
        "rate_cpu": _spread([n / c for n, c in zip(steps, cpu)]),  # world-steps per CPU second
        "rate_wall": _spread([n / w for n, w in zip(steps, wall)]),
        "cpu_s": _spread(cpu), "wall_s": _spread(wall),
        "cpu_over_wall": _spread([c / w for c, w in zip(cpu, wall)]),
        "setup_s": setup, "threads": threads, "info": dict(getattr(run, "info", {})),
    }


def pin(core: int | None = None) -> int:
    """Pin this process (and what it starts) to one CPU: ``core``, default the lowest it may use."""
    if core is None:
        core = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {core})
    return core


def write_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all (a temporary file beside it, renamed)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: str | Path, obj) -> None:
    write_atomic(path, json.dumps(obj, indent=1, sort_keys=True) + "\n")
