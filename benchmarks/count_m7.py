"""Instructions on the Cortex-M7: the navigation filter (tt_eskf) per IMU sample and per call, and the
RASTC law per step, executed as `make embedded`'s object code on QEMU's Cortex-M7 board (a count,
not a time: QEMU models no cycles).

`make m7` links benchmarks/m7 (startup, linker script, the counting program count_m7.c) against
build/embedded/libtiltri_ctrl_m7.a and newlib; this script runs it on `qemu-system-arm -M mps2-an500`
with `-icount shift=0` (one guest instruction = 1 ns of virtual time), reads what it prints by
semihosting, checks it and prints the table. How a call is counted exactly from a 25 MHz timer (40
instructions a tick) is in count_m7.c's header; in short, each call is run 40 times, its state
restored before each run, between readings of the timer, so one tick is one instruction of one run.

Checked before any figure is trusted (each a MISSED line when it fails): the calibration routines of
known length (calib.S) count exactly; every count's 40 runs took the same ticks to within one; a
straight run of each sequence (the calls once each, timed once) less the same run with every call
empty equals the sum of the per-call counts to within two ticks; the straight run ends in the same
state, byte for byte; every filter and law call returned TT_OK and the filter fused every measurement
(none rejected or dropped). Targets: the filter <= 48,000 instructions per 1 kHz IMU sample (10 % of
the 480,000 cycles a 480 MHz Cortex-M7 has per sample, at one instruction a cycle: a budget in
instructions, not a timing), and the RASTC step <= 5,000 instructions (count_step.py's bound on x86).
A count of one run: deterministic, so one run is enough. Exits 1 and prints MISSED when a target or a
check is missed, 2 when it could not run (no qemu-system-arm, no ELF).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

from _verdict import verdict

QEMU = "qemu-system-arm"
TIMEOUT_S = 900
IMU_BUDGET = 48000  # instructions per IMU sample: 10 % of 480 MHz / 1 kHz at 1 instruction a cycle
RASTC_BUDGET = 5000
NAV, COINCIDENT, RASTC = "nav", "nav_coincident", "rastc"


def run(elf: Path) -> tuple[int, list[str]]:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "semihosting.txt"
        cmd = [QEMU, "-M", "mps2-an500", "-display", "none", "-monitor", "none", "-serial", "none",
               "-chardev", f"file,id=semi,path={out}", "-semihosting-config", "enable=on,target=native,chardev=semi",
               "-icount", "shift=0,align=off,sleep=off", "-kernel", str(elf)]
        try:
            rc = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S).returncode
        except subprocess.TimeoutExpired:
            rc = -1
        return rc, out.read_text().splitlines() if out.exists() else []


class Result:
    """What the program printed, by kind of line."""

    def __init__(self, lines: list[str]):
        self.period = 0
        self.single = 0
        self.cal: list[tuple[str, int, int, int]] = []
        self.rows: dict[str, dict[str, tuple[int, int, int, int]]] = defaultdict(dict)
        self.worst: dict[str, tuple[int, int, str]] = {}
        self.total: dict[str, tuple[int, int, int]] = {}
        self.straight: dict[str, tuple[int, int, int]] = {}
        self.kinds: dict[str, list[tuple[int, int, int, int]]] = defaultdict(list)
        self.eskf: dict[str, int] = {}
        self.schedule: dict[str, tuple[int, ...]] = {}
        self.uneven = self.bad = -1
        self.done = False
        self.errors = [ln for ln in lines if ln.startswith(("error", "fault", "failed"))]
        for ln in lines:
            f = ln.split()
            if not f:
                continue
            if f[0] == "period":
                self.period, self.single = int(f[1]), int(f[2])
            elif f[0] == "cal":
                self.cal.append((f[1], int(f[2]), int(f[3]), int(f[4])))
            elif f[0] == "row":
                self.rows[f[1]][f[2]] = tuple(int(x) for x in f[3:7])
            elif f[0] == "worst":
                self.worst[f[1]] = (int(f[2]), int(f[3]), f[4] if len(f) > 4 else "")
            elif f[0] == "total":
                self.total[f[1]] = tuple(int(x) for x in f[2:5])
            elif f[0] == "straight":
                self.straight[f[1]] = tuple(int(x) for x in f[2:5])
            elif f[0] == "kind":
                self.kinds[f[1]].append(tuple(int(x) for x in f[2:6]))
            elif f[0] == "schedule":
                self.schedule[f[1]] = tuple(int(x) for x in f[2:9])
            elif f[0] == "eskf":
                self.eskf = {f[i]: int(f[i + 1]) for i in range(1, len(f) - 1, 2)}
            elif f[0] == "uneven":
                self.uneven = int(f[1])
            elif f[0] == "bad_status":
                self.bad = int(f[1])
            elif f[0] == "done":
                self.done = True


def mean(row: tuple[int, int, int, int]) -> float:
    return row[1] / row[0]


def describe(label: str) -> str:
    """tt_eskf_predict[baro] -> 'tt_eskf_predict, fusing baro'; step[none] -> 'filter step, no fusion'."""
    name, _, what = label.partition("[")
    what = what.rstrip("]")
    if name == "step":
        return "filter step, " + ("no fusion" if what == "none" else "fusing " + what)
    return name + (", fusing " + what if what else "")


def main(elf_path: str) -> int:
    elf = Path(elf_path)
    print("instructions on the Cortex-M7 (make embedded's float32 -O2 objects and newlib, on QEMU mps2-an500, "
          "-icount shift=0; instructions, not cycles: QEMU models no timing):")
    if shutil.which(QEMU) is None or not elf.exists():
        print(f"  not measured: {QEMU if shutil.which(QEMU) is None else elf} missing (run `make m7`)")
        return 2
    rc, lines = run(elf)
    r = Result(lines)
    if not r.done or not r.period:
        print(f"  not measured: the program did not finish (QEMU exit status {rc}); its last lines:")
        for ln in (r.errors or lines[-5:]):
            print("   ", ln)
        return 2
    P = r.period
    checks: list[tuple[bool, str]] = [(rc == 0, f"QEMU exit status {rc}")]

    # calibration
    wrong = [c for c in r.cal if c[2] != c[3]]
    print(f"  calibration: the timer ticks every {P} instructions (one pair of readings around 2,000,001 "
          f"instructions: {r.single} ticks); a count reads it around {P} runs of the call, a tick an instruction.")
    print("    routines of known length, counted/known: " + ", ".join(f"{c[0]}({c[1]}) {c[2]}/{c[3]}" for c in r.cal)
          + (": all exact" if not wrong else ""))
    checks.append((bool(r.cal) and not wrong,
                   f"calibration not exact: {', '.join(f'{c[0]}({c[1]}) counted {c[2]}, is {c[3]}' for c in wrong)}"))
    checks.append((r.uneven == 0, f"{r.uneven} counts whose runs differed by more than a tick"))
    checks.append((r.bad == 0, f"{r.bad} filter or law calls did not return TT_OK"))

    # the filter
    steps, samples, total = r.total[NAV]
    rows = r.rows[NAV]
    g_every, g_delay, b_every, b_delay, m_every, m_delay, decim = r.schedule[NAV]
    rate = 1000 // decim  # Hz: the IMU's 1 kHz over the decimation

    def hz(every: int) -> str:
        return f"{rate / every:g} Hz"

    print(f"  navigation filter tt_eskf ({r.eskf.get('error_states')} error states, state {r.eskf.get('state_bytes')} B, "
          f"horizon D = {r.eskf.get('delay')} filter samples, its table's defaults otherwise): {samples} IMU samples "
          f"at 1 kHz, the filter on every {decim}th ({steps} steps, {rate} Hz); GNSS {hz(g_every)} delayed {g_delay}, "
          f"baro {hz(b_every)} delayed {b_delay}, mag heading {hz(m_every)} delayed {m_delay} (filter samples):")
    print(f"    {'call':<46}{'calls':>7}{'mean':>10}{'min':>9}{'max':>9}")
    calls = sorted(k for k in rows if not k.startswith("step"))
    for k in calls + sorted(k for k in rows if k.startswith("step[")) + ["step"]:
        n, s, lo, hi = rows[k]
        print(f"    {describe(k) if k != 'step' else 'filter step, all':<46}{n:>7}{s / n:>10.0f}{lo:>9}{hi:>9}")
    extra = []
    for k in calls:
        name, _, what = k.partition("[")
        if what:
            plain = rows.get(name)
            cost = mean(rows[k]) - (mean(plain) if plain else 0)
            extra.append(f"{what.rstrip(']')} {cost:,.0f}" + (f" (over {name} fusing nothing)" if plain else f" (the {name} call)"))
    print("    per fusion: " + "; ".join(extra))
    wk, wn, wl = r.worst[NAV]
    ck, cn, cl = r.worst.get(COINCIDENT, (0, 0, ""))
    per_sample = total / samples
    print(f"    per filter step {total / steps:,.0f}; worst single step {wn:,} ({describe(wl)}); with the baro and "
          f"mag fusions on the GNSS step too (sensor phases moved) {cn:,} ({describe(cl)})")
    print(f"    per IMU sample {per_sample:,.0f}   [target <= {IMU_BUDGET:,}: 10 % of a 480 MHz M7's cycles per 1 kHz "
          "sample at 1 instruction a cycle]")
    checks.append((per_sample <= IMU_BUDGET, f"filter {per_sample:,.0f} instructions per IMU sample > {IMU_BUDGET:,}"))
    for seq in (NAV, COINCIDENT):
        for kind, fused, rejected, dropped in r.kinds[seq]:
            checks.append(((fused > 0 or kind >= 4) and rejected == 0 and dropped == 0,
                           f"{seq}: measurement kind {kind} fused {fused}, rejected {rejected}, dropped {dropped} "
                           "(want all fused)"))

    # the law
    n, s, lo, hi = r.rows[RASTC]["tt_rastc_step"]
    print(f"  rastc (paper parameters, bench_step.c's inputs, {n} steps): tt_rastc_step mean {s / n:,.0f}, "
          f"min {lo:,}, max {hi:,}   [target <= {RASTC_BUDGET:,}]")
    checks.append((s / n <= RASTC_BUDGET, f"rastc {s / n:,.0f} instructions per step > {RASTC_BUDGET:,}"))

    # straight runs against the sums of the counts
    for seq in (NAV, RASTC):
        a, b, same = r.straight[seq]
        straight, counted = (a - b) * P, r.total[seq][2]
        print(f"  check, {seq}: a straight run less its empty-call twin {straight:,} instructions, the counts' sum "
              f"{counted:,} (differ by {straight - counted:+}, allowed {2 * P}); same end state: {'yes' if same else 'no'}")
        checks.append((abs(straight - counted) <= 2 * P,
                       f"{seq}: straight run {straight:,} vs counted {counted:,}, more than {2 * P} apart"))
        checks.append((same == 1, f"{seq}: the straight run ended in another state than the counted one"))
    return verdict(checks)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
