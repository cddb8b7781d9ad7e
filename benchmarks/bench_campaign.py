"""Campaign throughput: runs per second of the 20 s paper scenario (the shipped envelope,
400 samples, all three laws) with 1 and 2 local worker processes, and the parallel
efficiency rate(2) / (2 rate(1)).

What is timed: the run phase of ``run_campaign`` (report=False), from the call to its return:
pool start-up (fork of the workers), every chunk, the Parquet writes and the pool shut-down.
The summary and plots that follow a campaign are not runs and are left out.

How: PAIRS pairs of a 1-worker and a 2-worker run, the order alternated pair by pair, so that
a change of machine speed or load weighs on both sides of a pair alike; the efficiency is taken
within each pair and the medians (min - max) over the pairs are reported.

Beside the rates, each run is taken apart so that a low or high efficiency can be traced:
  * pool start-up (call -> first chunk started) and shut-down (last chunk done -> return);
  * per-worker busy time and the idle worker time at the tail (chunk imbalance);
  * CPU time of the chunks: the same 1200 runs in both runs of a pair, so their ratio C1/C2 is
    1.00 on a CPU that keeps its speed; a ratio away from 1 means the CPU itself ran faster or
    slower (a virtual CPU shares its host), which no scheduling explains;
  * run-queue wait of the chunks (from /proc/thread-self/schedstat): time a worker was ready
    but another process held the CPU;
  * CPU time of the other processes on the machine (/proc/stat minus ours), steal time, and the
    1-minute load average before and after;
  * the net efficiency (W1 - wait1) / (2 W2 - wait2) x C2/C1, W the wall times: the efficiency
    with the run-queue wait taken out and the CPU time per run made equal, i.e. what the pool
    loses by itself.
benchmarks/README.md says what each figure showed and what to expect. About 65 s on a quiet
machine.

The runs go through the batch engine (tt_batch.h), a chunk's runs of one law in one batch.

Targets: median rate with 2 workers >= 150 runs/s, and >= 1000 runs/s (the batch engine's target for
a torque-level campaign); median efficiency >= 80 %. Exits 1 and prints MISSED when one is missed.
"""

from __future__ import annotations

import functools
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import tiltri.campaign.runner as runner  # noqa: E402
from tiltri.campaign import load_campaign, run_campaign  # noqa: E402
from _verdict import verdict  # noqa: E402

CAMPAIGN = ROOT / "scenarios" / "campaign_envelope.toml"
SAMPLES = 400
PAIRS = 5
TARGET_RATE = 150.0  # runs/s with 2 workers
TARGET_BATCH_RATE = 1000.0  # runs/s with 2 workers: the batch engine's target for a torque-level campaign
TARGET_EFFICIENCY = 0.80
CLK_TCK = os.sysconf("SC_CLK_TCK")

# ---- what the machine did ------------------------------------------------------------------


def _loadavg() -> float:
    with open("/proc/loadavg") as fh:
        return float(fh.read().split()[0])


def _cpustat() -> tuple[float, float]:
    """Seconds of CPU time the whole machine has spent busy, and in steal, since boot."""
    with open("/proc/stat") as fh:
        f = [int(x) for x in fh.readline().split()[1:]]
    user, nice, system, _idle, _iowait, irq, softirq, steal = f[:8]
    return (user + nice + system + irq + softirq) / CLK_TCK, steal / CLK_TCK


def _own_cpu() -> float:
    """CPU seconds of this process and of its children that have been waited for."""
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + ch.ru_utime + ch.ru_stime


def _runqueue_wait() -> float:
    """Seconds this thread has spent ready to run but waiting for a CPU."""
    try:
        with open("/proc/thread-self/schedstat") as fh:
            return int(fh.read().split()[1]) * 1e-9
    except (OSError, IndexError, ValueError):
        return math.nan


# ---- per-chunk timing ----------------------------------------------------------------------
# run_campaign calls tiltri.campaign.runner.run_chunk in this process (1 worker) or submits it to the
# pool, which pickles it by name; forked workers inherit the wrapped name. Each chunk appends
# one line to a file of its process: start, end, CPU time, run-queue wait.

_CHUNK_LOG: str | None = None


def _timed(fn):
    @functools.wraps(fn)
    def run_chunk(plan, samples):
        t0, c0, q0 = time.perf_counter(), time.thread_time(), _runqueue_wait()
        rows = fn(plan, samples)
        t1, c1, q1 = time.perf_counter(), time.thread_time(), _runqueue_wait()
        if _CHUNK_LOG is not None:
            with open(os.path.join(_CHUNK_LOG, f"{os.getpid()}.jsonl"), "a") as fh:
                fh.write(json.dumps([samples.start, t0, t1, c1 - c0, q1 - q0]) + "\n")
        return rows
    return run_chunk


CHUNK_TIMES = callable(getattr(runner, "run_chunk", None))
if CHUNK_TIMES:
    runner.run_chunk = _timed(runner.run_chunk)


def _read_chunks(folder: Path) -> dict[int, list[list[float]]]:
    out = {}
    for f in folder.glob("*.jsonl"):
        out[int(f.stem)] = [json.loads(line) for line in f.read_text().splitlines()]
    return out


def run_once(plan, workers: int) -> dict:
    """One timed run phase and what the machine did meanwhile."""
    global _CHUNK_LOG
    runs = plan.campaign.samples * len(plan.campaign.controllers)
    with tempfile.TemporaryDirectory() as tmp:
        logs = Path(tmp) / "chunks"
        logs.mkdir()
        _CHUNK_LOG = str(logs)
        la0, (busy0, steal0), own0 = _loadavg(), _cpustat(), _own_cpu()
        t0 = time.perf_counter()
        run_campaign(plan, Path(tmp) / "out", workers=workers, progress=False, report=False)
        t1 = time.perf_counter()
        own1, (busy1, steal1), la1 = _own_cpu(), _cpustat(), _loadavg()
        _CHUNK_LOG = None
        per = _read_chunks(logs)
    wall = t1 - t0
    r = {"workers": workers, "wall": wall, "rate": runs / wall, "load": (la0, la1),
         "others": max(0.0, (busy1 - busy0) - (own1 - own0)), "steal": steal1 - steal0}
    chunks = [c for cs in per.values() for c in cs]
    if len(chunks) == len(plan.chunks()):
        first, last = min(c[1] for c in chunks), max(c[2] for c in chunks)
        busy = sorted(sum(c[2] - c[1] for c in cs) for cs in per.values())
        r.update(startup=first - t0, shutdown=t1 - last, makespan=last - first, busy=busy,
                 idle=workers * (last - first) - sum(busy), cpu=sum(c[3] for c in chunks),
                 wait=sum(c[4] for c in chunks))
    return r


def cold_start() -> dict[str, float]:
    """What a fresh interpreter pays before its first run (forked workers inherit all of it)."""
    code = (
        "import json, time; t = time.perf_counter(); import tiltri.campaign as c; a = time.perf_counter();"
        "import pyarrow.parquet; b = time.perf_counter();"
        f"p = c.load_campaign({str(CAMPAIGN)!r}, samples=1); v, s = p.sample(0);"
        "d = time.perf_counter(); from tiltri.simulate import run_metrics; run_metrics(s, 'rastc');"
        "e = time.perf_counter(); run_metrics(s, 'rastc'); f = time.perf_counter();"
        "print(json.dumps(dict(tiltri=a - t, pyarrow=b - a, first_run=e - d, next_run=f - e)))")
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
        return json.loads(out)
    except (subprocess.CalledProcessError, ValueError):
        return {}


def _fmt(xs: list[float], f: str, scale: float = 1.0) -> str:
    xs = [x * scale for x in xs]
    return f"{statistics.median(xs):{f}} ({min(xs):{f}} - {max(xs):{f}})"


def main() -> int:
    plan = load_campaign(CAMPAIGN, samples=SAMPLES)
    runs = SAMPLES * len(plan.campaign.controllers)
    n_chunks = len(plan.chunks())
    cpus = len(os.sched_getaffinity(0))
    print(f"campaign, paper scenario 20 s, {SAMPLES} samples x {len(plan.campaign.controllers)} laws = "
          f"{runs} runs in {n_chunks} chunks of {plan.campaign.chunk_size}")
    try:
        autogroup = {"0": "off", "1": "on"}[Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip()]
    except (OSError, KeyError):
        autogroup = "unknown"
    print(f"  {cpus} CPUs usable, scheduler autogroup {autogroup}; {PAIRS} pairs of a 1- and a 2-worker run, "
          "order alternated")
    cold = cold_start()
    if cold:
        print(f"  cold start of a fresh interpreter (not timed below; forked workers inherit it): import tiltri "
              f"{cold['tiltri'] * 1e3:.0f} ms, pyarrow.parquet {cold['pyarrow'] * 1e3:.0f} ms, first run "
              f"{cold['first_run'] * 1e3:.1f} ms (next {cold['next_run'] * 1e3:.1f} ms)")
    else:
        print("  cold start of a fresh interpreter: not measured")
    # warm-up in this process (C library, pyarrow, file cache) and through a pool
    warm = load_campaign(CAMPAIGN, samples=2 * plan.campaign.chunk_size)
    run_once(warm, 1)
    if "cpu" in run_once(warm, 2):
        print("  workers forked from this process: per-chunk timings recorded in each worker")
    else:
        print("  workers not forked from this process: wall times only")

    pairs = []
    print("\n  pair order  1 worker  2 workers effic. |  C1 s  C2 s C1/C2 | start shut  busy w1 w2  tail |"
          " run-queue 1w 2w | others 1w 2w | load 1 min | net")
    for p in range(PAIRS):
        order = (1, 2) if p % 2 == 0 else (2, 1)
        res = {w: run_once(plan, w) for w in order}
        one, two = res[1], res[2]
        pair = {"r1": one["rate"], "r2": two["rate"], "eff": two["rate"] / (2 * one["rate"]), "one": one, "two": two}
        line = f"  {p + 1:>4}  {order[0]},{order[1]}  {one['rate']:6.1f}/s  {two['rate']:6.1f}/s  {pair['eff']:4.0%} |"
        if "cpu" in one and "cpu" in two:
            pair["speed"] = one["cpu"] / two["cpu"]
            # the same ratio with the time other processes held our CPUs taken out and the CPU time
            # per run made equal: what the pool itself loses (start-up, tail, our own parent process)
            pair["net"] = (one["wall"] - one["wait"]) / (2 * two["wall"] - two["wait"]) * two["cpu"] / one["cpu"]
            busy = " ".join(f"{b:4.2f}" for b in two["busy"])
            line += (f" {one['cpu']:5.2f} {two['cpu']:5.2f}  {pair['speed']:4.2f} |"
                     f" {two['startup'] * 1e3:3.0f}ms {two['shutdown'] * 1e3:2.0f}ms {busy:>9} {two['idle']:4.2f}s |"
                     f"   {one['wait']:5.2f} {two['wait']:5.2f} s |")
        else:
            line += "  (no per-chunk timings) |"
        line += (f" {one['others']:4.1f} {two['others']:4.1f} s | {res[order[0]]['load'][0]:.2f}->"
                 f"{res[order[1]]['load'][1]:.2f} |")
        if "net" in pair:
            line += f" {pair['net']:4.0%}"
        print(line, flush=True)
        pairs.append(pair)

    r1 = [p["r1"] for p in pairs]
    r2 = [p["r2"] for p in pairs]
    eff = [p["eff"] for p in pairs]
    m_r2, m_eff = statistics.median(r2), statistics.median(eff)
    print(f"\n  median (min - max) over the {PAIRS} pairs")
    print(f"  1 worker : {_fmt(r1, '6.1f')} runs/s")
    print(f"  2 workers: {_fmt(r2, '6.1f')} runs/s   [targets >= {TARGET_RATE:.0f} and >= {TARGET_BATCH_RATE:.0f} "
          "runs/s]")
    print(f"  parallel efficiency rate(2) / (2 rate(1)) within a pair: {_fmt(eff, '.0f', 100)} %"
          f"   [target >= {TARGET_EFFICIENCY:.0%}]")
    timed = [p for p in pairs if "speed" in p]
    if timed:
        two = [p["two"] for p in timed]
        one = [p["one"] for p in timed]
        print("  taken apart (2-worker run unless said):")
        print(f"    pool start-up {_fmt([t['startup'] for t in two], '.0f', 1e3)} ms, shut-down "
              f"{_fmt([t['shutdown'] for t in two], '.0f', 1e3)} ms, of {_fmt([t['wall'] for t in two], '.2f')} s")
        print(f"    tail (one worker idle, the other on its last chunk): {_fmt([t['idle'] for t in two], '.2f')} s"
              f" = {_fmt([t['idle'] / (2 * t['makespan']) for t in two], '.1f', 100)} % of 2 x makespan")
        print(f"    CPU time of the same {runs} runs: 1 worker {_fmt([t['cpu'] for t in one], '.2f')} s, "
              f"2 workers {_fmt([t['cpu'] for t in two], '.2f')} s, C1/C2 {_fmt([p['speed'] for p in timed], '.2f')}"
              "  (1.00 while the CPUs keep their speed)")
        print(f"    run-queue wait (ready, CPU held by another process): 1 worker "
              f"{_fmt([t['wait'] for t in one], '.2f')} s, 2 workers {_fmt([t['wait'] for t in two], '.2f')} s")
        print(f"    other processes' CPU time: during 1 worker {_fmt([t['others'] for t in one], '.1f')} s, "
              f"during 2 workers {_fmt([t['others'] for t in two], '.1f')} s; steal "
              f"{_fmt([t['steal'] for p in timed for t in (p['one'], p['two'])], '.2f')} s")
        print(f"    net efficiency, run-queue wait taken out and CPU time per run equalised: "
              f"{_fmt([p['net'] for p in timed], '.0f', 100)} %")
        unsteady = [abs(p["speed"] - 1) > 0.10 or p["two"]["wait"] > 0.05 * p["two"]["wall"] for p in timed]
        if any(unsteady):
            print(f"  note: {unsteady.count(True)} of {len(timed)} pairs ran on an unsteady machine (C1/C2 more "
                  "than 10 % from 1, or run-queue wait over 5 % of the 2-worker wall time): their efficiency "
                  "measures the machine as much as the pool; compare the net efficiency")
    else:
        print("  per-chunk timings not available (workers not forked from this process): wall times only")

    return verdict([(m_r2 >= TARGET_RATE, f"2-worker rate {m_r2:.1f} runs/s < {TARGET_RATE:.0f} runs/s"),
                    (m_r2 >= TARGET_BATCH_RATE, f"2-worker rate {m_r2:.1f} runs/s < {TARGET_BATCH_RATE:.0f} runs/s "
                     "(the batch engine's torque-level campaign target)"),
                    (m_eff >= TARGET_EFFICIENCY, f"parallel efficiency {m_eff:.0%} < {TARGET_EFFICIENCY:.0%}")])


if __name__ == "__main__":
    sys.exit(main())
