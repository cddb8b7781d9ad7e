"""Speed of the batch engine (tt_batch.h): 20 s torque-level runs at 1 kHz of the paper's plant,
many worlds in lockstep, against today's one-world loop, in one run.

How (benchmarks/batch/bench_batch.c, built into build/bench by ``make bench``; its path is the
argument, build/bench by default): ROUNDS rounds, each of
  * ``tiltri.simulate`` of the paper scenario, RUNS_PY runs per law, CPU time per run;
  * the C program's round: per law, the raw one-world loop (tt_sim_run logging t, e1, u and y_d as
    run_metrics has it log; median of 3 runs), the batch engine with 1 world (median of 3) and with
    1024 worlds (one call: 16 chunks of 64 lanes), wall and CPU time per world-step. The 1024
    worlds are the paper's scenario with the campaign envelope's draws (fixed seed).
All pinned to one CPU. Ratios are formed within a round; reported: the median over the rounds with
min and max, absolute figures beside. Then, for the paper's RASTC: the 2-core rate (two 1024-world
processes, one pinned to each CPU, RATE_S seconds side by side; beside a 1-core rate taken just
before), ``tiltri.run_metrics_batch`` of 256 scenarios end to end (Python filling the structs
included), and the time per pass of the engine's step (bench_batch_prof: the engine built with
TT_BATCH_PROFILE, time stamp counter around each pass), which says what bounds it.

Targets: the paper's RASTC at 1000 runs/s on 2 cores: >= 500 runs/s on one core with 1024 worlds
(median), and >= 1000 runs/s with the two processes. Exits 1 and prints MISSED when one is missed.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

import tiltri  # noqa: E402
from _verdict import verdict  # noqa: E402

ROUNDS = int(os.environ.get("BENCH_BATCH_ROUNDS", "3"))
RUNS_PY = 5
RATE_S = 3.0
LAWS = ("rastc", "rastc_nocuc", "smc")
STEPS = 20000  # controller steps of a 20 s run at 1 kHz
TARGET_1 = 500.0   # runs/s, one core
TARGET_2 = 1000.0  # runs/s, two cores


def _spread(xs: list[float], f: str, unit: str = "") -> str:
    return f"{statistics.median(xs):{f}}{unit} (min {min(xs):{f}}, max {max(xs):{f}})"


def _lines(out: str, key: str) -> list[dict]:
    rows = []
    for line in out.splitlines():
        words = line.split()
        if words and words[0] == key:
            rows.append({words[i]: words[i + 1] for i in range(0, len(words) - 1, 2)})
    return rows


def _run(cmd: list[str], cpu: int | None) -> str:
    if cpu is not None:
        cmd = ["taskset", "-c", str(cpu), *cmd]
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


def _simulate_cpu(scenario, law: str) -> float:
    c0 = time.process_time()
    tiltri.simulate(scenario, law)
    return time.process_time() - c0


def _loadavg() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "?"


def main() -> int:
    build = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "build" / "bench"
    exe, prof = build / "bench_batch", build / "bench_batch_prof"
    if not exe.exists() or not prof.exists():
        print(f"bench_batch: {exe} or {prof} missing (cmake -S benchmarks -B {build} && cmake --build {build})")
        return 2
    cpus = sorted(os.sched_getaffinity(0))
    cpu = cpus[0]
    os.sched_setaffinity(0, {cpu})
    scenario = tiltri.load_scenario(ROOT / "scenarios" / "paper.toml")
    for law in LAWS:
        tiltri.simulate(scenario, law)  # load the library, warm the caches
    load0 = _loadavg()

    py = {law: [] for law in LAWS}
    c_rows: list[dict] = []
    for r in range(ROUNDS):
        for law in LAWS:
            py[law].append(statistics.median(_simulate_cpu(scenario, law) for _ in range(RUNS_PY)) / STEPS * 1e9)
        c_rows += [dict(row, round=r) for row in _lines(_run([str(exe), "measure", "1"], cpu), "round")]
    info = _lines(_run([str(exe), "measure", "0"], cpu), "lanes")[0]

    print(f"batch engine, 20 s torque-level runs at 1 kHz (20000 steps), one CPU ({cpu}); {ROUNDS} rounds, "
          f"median (min, max); load average before {load0}, after {_loadavg()}")
    print(f"  work area {info['work_bytes']} B for any number of worlds ({info['lanes']} lanes a chunk); per world "
          f"{info['world_bytes']} B (tt_batch_world) + {info['result_bytes']} B (tt_batch_result) + the params it "
          f"points to (tt_plant_params {tiltri._core.load().T.by_c_name['tt_plant_params']._table_.size} B, shareable "
          f"law and loop params)")
    print("  ns per world-step [wall]; runs/s on 1 core = 1e9 / (ns x 20000)")
    medians = {}
    for law in LAWS:
        rows = [row for row in c_rows if row["law"] == law]
        one = [float(x["one_ns"]) for x in rows]
        w1 = [float(x["w1_ns"]) for x in rows]
        wn = [float(x["wN_ns"]) for x in rows]
        pys = py[law]
        medians[law] = statistics.median(wn)
        print(f"  {law}: completed {rows[-1]['completed']} of {rows[-1]['of']} worlds")
        print(f"    tiltri.simulate (CPU)    {_spread(pys, '8.1f', ' ns')}  {1e9 / STEPS / statistics.median(pys):7.0f} runs/s")
        print(f"    raw C loop (tt_sim_run)  {_spread(one, '8.1f', ' ns')}  {1e9 / STEPS / statistics.median(one):7.0f} runs/s")
        print(f"    batch, 1 world           {_spread(w1, '8.1f', ' ns')}  {1e9 / STEPS / statistics.median(w1):7.0f} runs/s")
        print(f"    batch, 1024 worlds       {_spread(wn, '8.1f', ' ns')}  {1e9 / STEPS / statistics.median(wn):7.0f} runs/s")
        print(f"    ratios (within a round): raw loop / batch 1024 {_spread([a / b for a, b in zip(one, wn)], '.2f', 'x')}; "
              f"simulate / batch 1024 {_spread([a / b for a, b in zip(pys, wn)], '.2f', 'x')}; "
              f"batch 1 / raw loop {_spread([a / b for a, b in zip(w1, one)], '.2f', 'x')}")

    # two cores: two processes side by side, beside one alone just before
    alone = _lines(_run([str(exe), "rate", "rastc", str(RATE_S)], cpu), "rate")[0]
    rate1 = float(alone["runs"]) / float(alone["wall_s"])
    procs = [subprocess.Popen(["taskset", "-c", str(c), str(exe), "rate", "rastc", str(RATE_S)], stdout=subprocess.PIPE,
                              text=True) for c in cpus[:2]]
    both = [_lines(p.communicate()[0], "rate")[0] for p in procs]
    rate2 = sum(float(x["runs"]) / float(x["wall_s"]) for x in both)
    cpu_share = [float(x["cpu_s"]) / float(x["wall_s"]) for x in both]
    print(f"  rastc, 1024-world batches for {RATE_S:g} s: 1 process {rate1:.0f} runs/s; {len(both)} processes on CPUs "
          f"{cpus[:2]} {rate2:.0f} runs/s (CPU / wall {', '.join(f'{x:.0%}' for x in cpu_share)}), "
          f"efficiency {rate2 / (len(both) * rate1):.0%}   [target >= {TARGET_2:.0f} runs/s on 2 cores]")

    # end to end from Python
    many = [scenario] * 256
    tiltri.run_metrics_batch(many[:8], "rastc")
    t0, c0 = time.perf_counter(), time.process_time()
    tiltri.run_metrics_batch(many, "rastc")
    wall, cpu_py = time.perf_counter() - t0, time.process_time() - c0
    print(f"  tiltri.run_metrics_batch, 256 paper scenarios, rastc: {wall * 1e3:.0f} ms wall ({len(many) / wall:.0f} "
          f"runs/s; CPU {cpu_py * 1e3:.0f} ms), structs filled in Python included")

    # where the time goes
    print("  per pass, ns per world-step (bench_batch_prof: one 1024-world batch with a time stamp counter read around "
          "each pass; its total beside the unprofiled median above says what the counters add):")
    for law in LAWS:
        row = _lines(_run([str(prof), "profile", law], cpu), "profile")[0]
        total = float(row["total_ns"])
        parts = {k: float(v) for k, v in row.items() if k not in ("profile", "law", "lanes", "total_ns")}
        libm = parts["law_exp"] + parts["plant_trig_and_checks"] + parts["exo_anchor_steps"]
        vector = parts["law_front"] + parts["law_back"] + parts["plant_rk4"] + parts["exo"]
        print(f"    {law}: total {total:.1f} (unprofiled {medians[law]:.1f}); "
              + ", ".join(f"{k} {v:.1f}" for k, v in parts.items()))
        print(f"      the scalar passes around libm (exp; sincos of the end state, with the stop checks; the "
              f"steps that anchor the exogenous sines on sin and cos) {libm:.1f} ({libm / total:.0%}); the "
              f"vectorised passes (law, plant RK4, the sines' recurrence) {vector:.1f} ({vector / total:.0%})")

    med1 = 1e9 / STEPS / medians["rastc"]
    checks = [(med1 >= TARGET_1, f"rastc, 1024 worlds on 1 core: {med1:.0f} runs/s < {TARGET_1:.0f} runs/s "
                                 f"({medians['rastc']:.1f} ns per world-step; 500 runs/s needs 100 ns)"),
              (rate2 >= TARGET_2, f"rastc on 2 cores: {rate2:.0f} runs/s < {TARGET_2:.0f} runs/s")]
    return verdict(checks)


if __name__ == "__main__":
    sys.exit(main())
