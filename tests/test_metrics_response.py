"""The indices practitioners report (docs/metrics.md): per-axis ISE, overshoot and 2 % settling
after each set-point change, recovery after each fault onset. Against analytic responses built as
arrays, then on runs."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tiltri
from scipy.optimize import brentq
from tiltri.metrics import RECOVERY_BAND_DEG, RESPONSE_METRIC_NAMES, compute_metrics, recovery_time, step_response

from helpers import ROOT, paper_dict

DT = 1e-4


def second_order(t, t0, a, b, zeta, wn):
    """The underdamped unit-step response of wn^2 / (s^2 + 2 zeta wn s + wn^2), from a to b at t0."""
    tau = np.maximum(np.asarray(t, float) - t0, 0.0)
    wd = wn * math.sqrt(1 - zeta**2)
    g = 1 - np.exp(-zeta * wn * tau) * (np.cos(wd * tau) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * tau))
    return a + (b - a) * g


def exact_overshoot(zeta):
    return 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))


def exact_settling(t0, a, b, zeta, wn, band=0.02, t_max=60.0):
    """The last time |y - b| = band |b - a|, refined by brentq from a fine grid."""
    f = lambda s: abs(second_order(s, t0, a, b, zeta, wn) - b) - band * abs(b - a)  # noqa: E731
    grid = np.arange(t0, t0 + t_max, 1e-4)
    outside = np.flatnonzero(f(grid) > 0)
    k = outside[-1]
    return brentq(f, grid[k], grid[k + 1], xtol=1e-13) - t0


@pytest.mark.parametrize("zeta, wn, a, b", [(0.3, 4.0, 1.0, 3.0), (0.5, 2.0, 0.2, -0.4), (0.7, 10.0, -1.0, -0.5)])
def test_step_response_of_a_second_order_system(zeta, wn, a, b):
    t = np.arange(0.0, 20.0 + DT / 2, DT)
    y = second_order(t, 2.0, a, b, zeta, wn)
    over, settle = step_response(t, y, 2.0, a, b)
    assert over == pytest.approx(exact_overshoot(zeta), rel=1e-6)
    assert abs(settle - exact_settling(2.0, a, b, zeta, wn)) <= DT
    # the overshoot is a fraction of the step: the same response scaled and shifted gives the same
    assert step_response(t, 5 * y + 1, 2.0, 5 * a + 1, 5 * b + 1) == pytest.approx((over, settle), rel=1e-9)


def test_overdamped_response_has_no_overshoot_and_settles_when_its_exponential_says():
    t = np.arange(0.0, 10.0 + DT / 2, DT)
    tau = 0.4
    y = np.where(t > 1.0, 2.0 * (1 - np.exp(-(t - 1.0) / tau)), 0.0)  # first order, 0 -> 2 at 1 s
    over, settle = step_response(t, y, 1.0, 0.0, 2.0)
    assert over == 0.0
    assert abs(settle - tau * math.log(1 / 0.02)) <= DT


def test_never_settled_and_windows():
    t = np.arange(0.0, 10.0 + DT / 2, DT)
    y = second_order(t, 1.0, 0.0, 1.0, 0.05, 2.0)  # barely damped: outside 2 % at 10 s
    assert math.isnan(step_response(t, y, 1.0, 0.0, 1.0)[1])
    # the window ends at the next change: only the samples up to it count
    over_all = step_response(t, y, 1.0, 0.0, 1.0)[0]
    over_early = step_response(t, y, 1.0, 0.0, 1.0, t_end=1.5)[0]
    assert over_early < over_all
    assert all(math.isnan(x) for x in step_response(t, y, 1.0, 0.5, 0.5))  # no step
    assert all(math.isnan(x) for x in step_response(t, y, 20.0, 0.0, 1.0))  # no sample after it


def _three_axis_run(zetas=(0.3, 0.5, 0.7), wn=4.0):
    """t, e1, u, y_d and setpoints of a made-up run: steps at 2 s and 8 s, each axis a second-order response."""
    t = np.arange(0.0, 16.0 + DT / 2, DT)
    times = np.array([2.0, 8.0])
    values = np.deg2rad([[0.0, 0.0, 1.0], [3.0, -2.0, 1.0], [1.0, 0.0, 1.0]])  # yaw never moves
    y_d = np.where((t > 8.0)[:, None], values[2], np.where((t > 2.0)[:, None], values[1], values[0]))
    Z = np.empty_like(y_d)
    for i, z in enumerate(zetas):
        first = second_order(t, 2.0, values[0, i], values[1, i], z, wn)
        # the second response starts from where the first one is at 8 s (close to settled)
        Z[:, i] = np.where(t > 8.0, second_order(t, 8.0, first[t <= 8.0][-1], values[2, i], z, wn), first)
    return t, Z - y_d, np.zeros_like(Z), y_d, (times, values)


def test_compute_metrics_reports_the_worst_change_of_each_axis():
    t, e1, u, y_d, setpoints = _three_axis_run()
    m = compute_metrics(t, e1, u, y_d=y_d, setpoints=setpoints)
    assert m.overshoot_roll_pct == pytest.approx(exact_overshoot(0.3), rel=2e-3)
    assert m.overshoot_pitch_pct == pytest.approx(exact_overshoot(0.5), rel=2e-3)
    assert math.isnan(m.overshoot_yaw_pct) and math.isnan(m.settling_yaw_s)  # yaw has no step
    assert m.overshoot_max_pct == m.overshoot_roll_pct
    # the roll steps are 3 then 2 deg: each settles by its own band; the worst is reported
    s1, s2 = exact_settling(2.0, 0.0, 3.0, 0.3, 4.0), exact_settling(8.0, 3.0, 1.0, 0.3, 4.0)
    assert abs(m.settling_roll_s - max(s1, s2)) < 2e-3
    assert abs(m.settling_pitch_s - exact_settling(2.0, 0.0, -2.0, 0.5, 4.0)) <= DT + 1e-9
    assert m.settling_max_s == max(m.settling_roll_s, m.settling_pitch_s)
    # without the set-points there is no step response, the per-axis ISE stays
    bare = compute_metrics(t, e1, u)
    assert math.isnan(bare.overshoot_max_pct) and bare.ise_roll_deg2s == m.ise_roll_deg2s


def test_per_axis_ise_against_the_integral_of_a_sine():
    t = np.arange(0.0, 4.0 + DT / 2, DT)
    amp = np.deg2rad([1.0, 2.0, 0.5])
    e1 = amp * np.sin(2 * np.pi * t)[:, None]  # four whole periods: the integral of sin^2 is T/2
    m = compute_metrics(t, e1, np.zeros_like(e1))
    expect = np.array([1.0, 4.0, 0.25]) * 2.0
    got = [m.ise_roll_deg2s, m.ise_pitch_deg2s, m.ise_yaw_deg2s]
    np.testing.assert_allclose(got, expect, rtol=1e-7)
    assert sum(got) == pytest.approx(m.ise_deg2s, rel=1e-12)


def _fault_error(t, onset, peak_deg, tau, pre_deg):
    """max-norm error: pre_deg of ripple before the onset, then a jump to peak_deg decaying with tau."""
    ripple = pre_deg * np.abs(np.sin(7 * t))
    jump = np.where(t >= onset, peak_deg * np.exp(-(t - onset) / tau), 0.0)
    e = np.deg2rad(np.maximum(ripple, jump))
    return np.stack([e, 0.3 * e, -0.5 * e], axis=1)


@pytest.mark.parametrize("pre_deg", [0.2, 0.8])
def test_recovery_time_of_a_decaying_error(pre_deg):
    t = np.arange(0.0, 12.0 + DT / 2, DT)
    tau, onset = 0.6, 5.0
    e1 = _fault_error(t, onset, 3.0, tau, pre_deg)
    band = max(RECOVERY_BAND_DEG, pre_deg * np.abs(np.sin(7 * t[(t >= 4.0) & (t < 5.0)])).max())
    assert abs(recovery_time(t, e1, onset) - tau * math.log(3.0 / band)) <= DT
    m = compute_metrics(t, e1, np.zeros_like(e1), fault_onsets=(onset,))
    assert m.fault_onsets_s == (5.0,) and m.recovery_s == m.recovery_times_s[0] == recovery_time(t, e1, onset)


def test_recovery_windows_and_edge_cases():
    t = np.arange(0.0, 12.0 + DT / 2, DT)
    e1 = _fault_error(t, 5.0, 3.0, 0.6, 0.2)
    assert math.isnan(recovery_time(t, e1, 5.0, t_end=5.5))   # still outside when the next event comes
    small = _fault_error(t, 5.0, 0.3, 0.6, 0.2)
    assert recovery_time(t, small, 5.0) == 0.0                # never left the band
    stuck = _fault_error(t, 5.0, 3.0, 1e9, 0.2)
    assert math.isnan(recovery_time(t, stuck, 5.0))           # never recovers
    # several onsets: each measured up to the next one (or a set-point change), the worst reported
    m = compute_metrics(t, e1, np.zeros_like(e1), y_d=np.zeros_like(e1), fault_onsets=(5.0, 0.0, 5.4, 30.0),
                        setpoints=(np.array([9.0]), np.zeros((2, 3))))
    assert m.fault_onsets_s == (5.0, 5.4)  # only onsets inside the run
    assert math.isnan(m.recovery_times_s[0]) and not math.isnan(m.recovery_times_s[1])
    assert math.isnan(m.recovery_s)
    assert math.isnan(compute_metrics(t, e1, np.zeros_like(e1)).recovery_s)  # no onset


# ---- on runs -------------------------------------------------------------------------------------

def test_paper_step_response_from_the_logged_attitude(paper_runs):
    res = paper_runs["rastc"]
    m = res.metrics
    times, values = res.setpoints
    assert list(times) == [10.0]
    after = res.t > 10.0
    a, b = values
    for i, axis in enumerate(("roll", "pitch", "yaw")):
        d = b[i] - a[i]
        over = 100 * max(0.0, np.max((res.Z[after, i] - b[i]) * np.sign(d))) / abs(d)
        assert getattr(m, f"overshoot_{axis}_pct") == pytest.approx(over, rel=1e-9)
        ts = getattr(m, f"settling_{axis}_s")
        inside = np.abs(res.Z[:, i] - b[i]) <= 0.02 * abs(d)
        k = np.searchsorted(res.t, 10.0 + ts - 1e-9)
        assert inside[k:].all() and not inside[k - 1], axis  # settled from there on, not a sample earlier
    assert m.overshoot_roll_pct == pytest.approx(5.739, abs=1e-3)
    assert m.settling_max_s == pytest.approx(6.908, abs=1e-3)
    assert math.isnan(m.recovery_s) and m.recovery_times_s == ()


def test_min_jerk_transitions_cut_the_overshoot():
    d = paper_dict()
    d["command"].update(transition="min_jerk", transition_s=1.0)
    smooth = tiltri.simulate(tiltri.parse_scenario(d, "mj"), "rastc").metrics
    raw = tiltri.simulate(ROOT / "scenarios" / "paper.toml", "rastc").metrics
    assert smooth.overshoot_max_pct < 0.5 * raw.overshoot_max_pct, (smooth.overshoot_max_pct, raw.overshoot_max_pct)


def test_recovery_after_a_rotor_fault_on_the_vehicle():
    res = tiltri.simulate(ROOT / "scenarios" / "vehicle_rotor_fault.toml", "rastc_nocuc")
    m = res.metrics
    assert m.fault_onsets_s == (12.0,)
    rec = m.recovery_times_s[0]
    assert rec == pytest.approx(4.85, abs=2e-3)
    err = np.rad2deg(np.abs(res.e1).max(axis=1))
    band = max(RECOVERY_BAND_DEG, err[(res.t >= 11.0) & (res.t < 12.0)].max())
    window = res.t >= 12.0 + rec - 1e-9  # no set-point change after the fault: the window runs to the end
    assert (err[window] <= band).all() and err[np.searchsorted(res.t, 12.0 + rec - 1e-9) - 1] > band


def test_a_fault_onset_ends_the_window_of_the_set_point_change_before_it():
    """The step at 10 s settles before the fault at 12 s: its settling is measured up to the
    fault, not failed by it."""
    res = tiltri.simulate(ROOT / "scenarios" / "vehicle_rotor_fault.toml", "rastc_nocuc")
    y = res.y_d + res.e1
    a, b = np.deg2rad([[3.0, 0.0, -2.0], [-3.0, 3.0, 4.0]])
    for i, axis in enumerate(("roll", "pitch", "yaw")):
        _, settle_cut = step_response(res.t, y[:, i], 10.0, a[i], b[i], 12.0)
        _, settle_open = step_response(res.t, y[:, i], 10.0, a[i], b[i])
        assert getattr(res.metrics, f"settling_{axis}_s") == settle_cut and 0.0 < settle_cut < 2.0, axis
    assert math.isnan(settle_open) or settle_open > 2.0  # without the cut the fault spoils the settling


@pytest.mark.parametrize("law", tiltri.PAPER_CONTROLLERS)
def test_fault_onset_scenario_lists_both_onsets(law):
    res = tiltri.simulate(ROOT / "scenarios" / "fault_onset.toml", law)
    m = res.metrics
    assert m.fault_onsets_s == (5.0, 12.0)
    assert m.recovery_times_s == (0.0, 0.0)  # the error stays within 0.5 deg through both faults
    err = np.rad2deg(np.abs(res.e1).max(axis=1))
    assert err[(res.t >= 5.0) & (res.t < 10.0)].max() <= 0.5 and err[res.t >= 12.0].max() <= 0.5


def test_run_metrics_gives_the_same_response_indices_as_simulate():
    path = ROOT / "scenarios" / "vehicle_rotor_fault.toml"
    full = tiltri.simulate(path, "rastc_nocuc").metrics
    lean = tiltri.run_metrics(path, "rastc_nocuc")[0]
    assert lean.recovery_times_s == full.recovery_times_s and lean.fault_onsets_s == full.fault_onsets_s == (12.0,)
    for name in RESPONSE_METRIC_NAMES:
        assert getattr(lean, name) == pytest.approx(getattr(full, name), rel=1e-12, nan_ok=True), name
    assert not math.isnan(lean.settling_max_s)


def test_a_diverged_run_has_no_response_indices():
    d = paper_dict()
    d["uncertainty"]["coefficient"] = 2000.0  # overwhelms SMC within the run (tests/test_cli.py)
    res = tiltri.simulate(tiltri.parse_scenario(d, "wild"), "smc")
    assert res.status == "diverged"
    m = res.metrics
    assert math.isnan(m.overshoot_max_pct) and math.isnan(m.ise_roll_deg2s) and m.recovery_times_s == ()
