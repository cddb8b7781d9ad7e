"""benchmarks/peers: world-steps per second of tiltri and of crazyflow (a JAX quadrotor simulator),
each on one core, at 1 world and at 1024 worlds; the ratio tiltri / crazyflow beside them.

Run by ``make bench-peers`` (not by ``make bench`` or ``make test``), in the project's environment;
crazyflow runs in its own (build/peers-venv, made by the target) as a child process: the two never
share an interpreter. README.md beside this file says what each side integrates and how to read
the ratio.

Order: a reference (7 single tiltri vehicle_real runs), the one-core check of crazyflow (a short
1024-world run unpinned with the XLA flags: CPU / wall <= 1), crazyflow's rows in float32 and in
float64 (one child each, pinned with ``taskset -c CORE``), tiltri's rows (this process, pinned to
the same core), the reference again. A world-step is one world advanced by one 1 ms step, its
controller included. Rates are world-steps per second of CPU time of the process (all its
threads; median, min and max of the repetitions), the wall-time rate and CPU / wall beside them:
on a machine shared with other work, CPU / wall below 1 is the time others held the core.

Writes results.json and results.md (atomically) beside this file, or under --out. No target is
checked by exit status: the target (tiltri's batch engine on the vehicle >= 3x crazyflow batched)
is printed beside the figures, met or missed. Exits 2 when a side could not run.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
ONE_THREAD = {"OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
for _k, _v in ONE_THREAD.items():  # before numpy is imported (by tiltri)
    os.environ.setdefault(_k, _v)
XLA_FLAGS = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads=1"

sys.path.insert(0, str(HERE))
from _harness import measure, pin, write_atomic, write_json  # noqa: E402

BASELINE = "crazyflow f32 scan"  #: the peer row the ratios divide by: crazyflow as it is meant to run
TARGET = 3.0  #: the issue's target for tiltri's batch engine, at 1024 worlds


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def _loadavg() -> float:
    try:
        with open("/proc/loadavg") as fh:
            return float(fh.read().split()[0])
    except OSError:
        return float("nan")


def _git(*args: str) -> str:
    try:
        return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return ""


def _peer(peer_python: Path, out: Path, extra: list[str], env: dict, core: int | None, all_cpus) -> dict:
    """One child of crazyflow_side.py; its JSON, or SystemExit(2) with its error output."""
    cmd = [str(peer_python), str(HERE / "crazyflow_side.py"), "--out", str(out), *extra]
    if core is not None:
        cmd = ["taskset", "-c", str(core), *cmd]
    scratch = ROOT / "build" / "peers-scratch"  # MuJoCo writes MUJOCO_LOG.TXT into the working folder
    scratch.mkdir(parents=True, exist_ok=True)
    child_env = {**os.environ, **ONE_THREAD, "XLA_FLAGS": XLA_FLAGS, **env}
    child_env.pop("PYTHONPATH", None)
    proc = subprocess.run(cmd, cwd=scratch, env=child_env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          preexec_fn=(lambda: os.sched_setaffinity(0, all_cpus)) if core is None else None)
    for line in proc.stderr.splitlines():
        if line.startswith("  crazyflow"):
            print(line, flush=True)
    if proc.returncode != 0:
        print(proc.stdout[-4000:] + proc.stderr[-4000:], file=sys.stderr)
        raise SystemExit(f"bench-peers: crazyflow_side.py {' '.join(extra)} failed (exit {proc.returncode})")
    return json.loads(out.read_text())


def _reference(repeats: int = 7) -> dict:
    """CPU time of single tiltri vehicle_real runs: the same work before and after, a drift check."""
    import tiltri
    from tiltri_side import LAW, scenarios

    s = scenarios("vehicle_real", 1)[0]
    tiltri.simulate(s, LAW)
    t = []
    for _ in range(repeats):
        c0 = time.process_time()
        tiltri.simulate(s, LAW)
        t.append(time.process_time() - c0)
    return {"median_ms": statistics.median(t) * 1e3, "min_ms": min(t) * 1e3, "max_ms": max(t) * 1e3}


def _fmt_rate(r: dict) -> str:
    return f"{r['median']:.3g} ({r['min']:.3g} - {r['max']:.3g})"


def _table(rows: list[dict], base: dict[int, float]) -> list[str]:
    out = ["| engine | worlds | world-steps/s, CPU time: median (min - max) | us per world-step | "
           "world-steps/s, wall | CPU / wall | / crazyflow f32 scan |",
           "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        rate = r["rate_cpu"]["median"]
        ratio = f"{rate / base[r['worlds']]:.2f}x" if r["worlds"] in base else "-"
        out.append(f"| {r['engine']} | {r['worlds']} | {_fmt_rate(r['rate_cpu'])} | {1e6 / rate:.3f} | "
                   f"{r['rate_wall']['median']:.3g} | {r['cpu_over_wall']['median']:.2f} | {ratio} |")
    return out


def _info(r: dict) -> str:
    i = r["info"]
    parts = []
    if "statuses" in i:
        parts.append("statuses " + ", ".join(f"{k} {v}" for k, v in sorted(i["statuses"].items())))
    if "dtype" in i:
        parts.append(f"{i['dtype']}, finite {i.get('finite')}, compiled while timed {i.get('compiled_while_timed')}, "
                     f"tilt error at the end {i.get('max_tilt_error_deg', float('nan')):.3g} deg, "
                     f"z {i.get('z_min_m', float('nan')):.2f} - {i.get('z_max_m', float('nan')):.2f} m, "
                     f"first (compiling) run {i.get('first_run_s', float('nan')):.1f} s")
    t = r["threads"]
    parts.append(f"{t['threads_on_cpu']} thread(s) on a CPU (largest share {t['top_thread_share']:.2f})")
    parts.append(f"set-up {r['setup_s']:.1f} s, {r['repeats']} repetitions of {r['world_steps']} world-steps")
    return f"* {r['engine']}, W = {r['worlds']}: " + "; ".join(parts)


def _markdown(res: dict) -> str:
    m = res["machine"]
    lines = [
        "# benchmarks/peers: results",
        "",
        f"Measured {res['date']} on {m['cpu']}, {m['cpus']} CPUs ({m['kernel']}), one core each (core {res['core']}); "
        f"load average {m['load_before']:.2f} before, {m['load_after']:.2f} after; took {res['took_s']:.0f} s.",
        f"tiltri {res['tiltri']['commit']} from `{res['tiltri']['path']}`; crazyflow {res['crazyflow']['version']}, "
        f"jax {res['crazyflow']['jax']} / jaxlib {res['crazyflow']['jaxlib']}, XLA_FLAGS=\"{XLA_FLAGS}\".",
        "",
        *_table(res["rows"], res["baseline_rate"]),
        "",
        "Ratio tiltri / crazyflow at the most worlds (each tiltri row over crazyflow's rows at the same W):",
        "",
    ]
    for x in res["ratios"]:
        lines.append(f"* {x['tiltri']} / {x['crazyflow']}, W = {x['worlds']}: **{x['ratio']:.2f}x** "
                     f"({x['tiltri_rate']:.3g} / {x['crazyflow_rate']:.3g} world-steps/s)")
    ref = res["reference"]
    lines += [
        "",
        f"The target, >= {TARGET:g}x at 1024 worlds, is for tiltri's batch engine on the vehicle (the row "
        "\"tiltri vehicle batch\"). The simulate rows run the worlds one after the other; the campaign row "
        "runs them through run_campaign, whose chunks of 25 go through the same engine.",
        "",
        "One core: every row ran pinned (crazyflow under `taskset -c`, tiltri by its own affinity); "
        "per row below, the threads that took at least 5 % of its CPU time while timed.",
        *(f"Check of crazyflow unpinned (affinity {c['affinity']}), {label}: {c['worlds']} worlds for "
          f"{c['wall_s']:.1f} s, CPU / wall {c['cpu_over_wall']:.2f}, {c['threads_on_cpu']} of {c['threads']} threads "
          f"on a CPU (largest share {c['top_thread_share']:.2f}), run-queue wait {c['runqueue_wait_s']:.2f} s, "
          f"{c['rate_cpu']:.3g} world-steps per CPU second." for label, c in res["check"].items()),
        f"Reference (single tiltri vehicle_real run, CPU time): {ref['before']['median_ms']:.2f} ms before, "
        f"{ref['after']['median_ms']:.2f} ms after (medians of 7): the machine's speed moved by "
        f"{100 * (ref['after']['median_ms'] / ref['before']['median_ms'] - 1):+.0f} % over the run.",
        "",
        "Per row:",
        "",
        *(_info(r) for r in res["rows"]),
        "",
    ]
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--peer-python", default=str(ROOT / "build" / "peers-venv" / "bin" / "python"))
    ap.add_argument("--worlds", default="1,1024")
    ap.add_argument("--repeats-one", type=int, default=7, help="repetitions at 1 world")
    ap.add_argument("--repeats-many", type=int, default=3, help="repetitions of tiltri's rows at more worlds")
    ap.add_argument("--peer-repeats-many", type=int, default=5, help="repetitions of crazyflow's rows at more worlds")
    ap.add_argument("--no-f64", action="store_true", help="leave out crazyflow's float64 rows")
    ap.add_argument("--core", type=int, default=None)
    ap.add_argument("--out", default=str(HERE))
    a = ap.parse_args()
    peer_python = Path(os.path.abspath(a.peer_python))  # not resolve(): the venv's python is a link
    if not peer_python.exists():
        print(f"bench-peers: {peer_python} is missing: `make bench-peers` creates it (crazyflow in its own venv)",
              file=sys.stderr)
        return 2
    worlds = [int(x) for x in a.worlds.split(",")]
    t_start = time.perf_counter()
    all_cpus = os.sched_getaffinity(0)
    load_before = _loadavg()
    core = pin(a.core)

    import tiltri
    from tiltri_side import ENGINES

    print(f"bench-peers: one core each (core {core}); tiltri from {Path(tiltri.__file__).parent}", flush=True)
    ref_before = _reference()
    with tempfile.TemporaryDirectory(prefix="bench-peers-") as tmp:
        tmp = Path(tmp)
        checks = {}
        for label, flags in (("with the XLA flags", XLA_FLAGS), ("without them", "")):
            print(f"crazyflow one-core check, unpinned, {label} ...", flush=True)
            c = _peer(peer_python, tmp / "check.json", ["--check"], {"XLA_FLAGS": flags}, None, all_cpus)["check"]
            checks[label] = c
            print(f"  CPU / wall {c['cpu_over_wall']:.2f}, threads on a CPU {c['threads_on_cpu']}", flush=True)
        peers = []
        for precision, env in (("f32", {"JAX_ENABLE_X64": "0"}), ("f64", {"JAX_ENABLE_X64": "1"})):
            if precision == "f64" and a.no_f64:
                continue
            print(f"crazyflow {precision} ...", flush=True)
            peers.append(_peer(peer_python, tmp / f"{precision}.json",
                               ["--worlds", a.worlds, "--repeats-one", str(a.repeats_one),
                                "--repeats-many", str(a.peer_repeats_many)], env, core, all_cpus))
    rows = [r for p in peers for r in p["rows"]]
    print("tiltri ...", flush=True)
    for engine in ENGINES:
        for w in worlds:
            r = measure(engine, w, a.repeats_one if w == 1 else a.repeats_many)
            rows.append(r)
            print(f"  {r['engine']:<28} W={w:<5} {r['rate_cpu']['median']:.3e} world-steps/s (CPU), "
                  f"CPU/wall {r['cpu_over_wall']['median']:.2f}", flush=True)
    ref_after = _reference()

    base = {r["worlds"]: r["rate_cpu"]["median"] for r in rows if r["engine"] == BASELINE}
    top = max(worlds)
    ratios = [{"tiltri": t["engine"], "crazyflow": c["engine"], "worlds": top, "ratio": t["rate_cpu"]["median"] /
               c["rate_cpu"]["median"], "tiltri_rate": t["rate_cpu"]["median"], "crazyflow_rate": c["rate_cpu"]["median"]}
              for t in rows if t["engine"].startswith("tiltri") and t["worlds"] == top
              for c in rows if c["engine"].startswith("crazyflow") and "scan" in c["engine"] and c["worlds"] == top]
    commit = _git("rev-parse", "--short", "HEAD")
    if _git("status", "--porcelain", "--untracked-files=no"):
        commit += " (with uncommitted changes)"
    res = {
        "date": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "machine": {"cpu": _cpu_model(), "cpus": os.cpu_count(), "kernel": f"{platform.system()} {platform.release()}",
                    "load_before": load_before, "load_after": _loadavg()},
        "core": core, "took_s": time.perf_counter() - t_start,
        "tiltri": {"commit": commit, "path": str(Path(tiltri.__file__).parent), "python": platform.python_version()},
        "crazyflow": {"version": peers[0]["crazyflow"], "jax": peers[0]["jax"], "jaxlib": peers[0]["jaxlib"],
                      "python": peers[0]["python"], "xla_flags": XLA_FLAGS},
        "check": checks, "reference": {"before": ref_before, "after": ref_after},
        "baseline": BASELINE, "baseline_rate": base, "target": TARGET, "ratios": ratios, "rows": rows,
    }
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / "results.json", res)
    md = _markdown(res)
    write_atomic(out / "results.md", md)
    print()
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
