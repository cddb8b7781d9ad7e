"""Commands beyond raw steps: CSV trajectories (a C2 cubic spline the core evaluates) and
minimum-jerk transitions between set-points, end to end through the C loop."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import tiltri
from scipy.interpolate import CubicSpline
from tiltri.controllers import ControlOutput
from tiltri.scenario import ScenarioError

from helpers import ROOT, paper_dict


class RefRecorder:
    """A PD law that reports what the loop handed it: e1 = yd_dot, e2 = yd_ddot (y_d is logged
    anyway), so the core's derivatives reach the Result."""

    def init(self):
        return None

    def step(self, state, meas, ref, dt):
        u = -4.0 * (meas.Z - ref.yd) - 1.0 * meas.Omega
        return state, ControlOutput(u=u, e1=ref.yd_dot, e2=ref.yd_ddot)


def write_csv(path, t, deg, header="t_s,phi_deg,theta_deg,psi_deg"):
    rows = "\n".join(",".join(f"{x:.17g}" for x in (ti, *d)) for ti, d in zip(t, deg, strict=True))
    path.write_text(header + "\n" + rows + "\n")
    return path


def csv_scenario(tmp_path, csv_name="traj.csv", duration=2.0, **command):
    path = tmp_path / "s.toml"
    lines = [f"extends = {json.dumps(str(ROOT / 'scenarios' / 'paper.toml'))}", "[simulation]",
             f"duration_s = {duration}", "[command]", "step_times_s = []", "values_deg = []",
             *(f"{k} = {json.dumps(v)}" for k, v in {"csv": csv_name, **command}.items())]
    path.write_text("\n".join(lines) + "\n")
    return path


def uneven_trajectory(n=200, seed=3):
    rng = np.random.default_rng(seed)
    t = 0.1 + np.cumsum(rng.uniform(0.002, 0.02, n))
    deg = np.cumsum(rng.normal(0.0, 0.5, (n, 3)), axis=0)
    return t, deg


@pytest.mark.parametrize("boundary", ["clamped", "natural", "not-a-knot"])
def test_core_evaluates_scipys_spline_and_its_derivatives(tmp_path, boundary):
    t, deg = uneven_trajectory()
    write_csv(tmp_path / "traj.csv", t, deg)
    s = tiltri.load_scenario(csv_scenario(tmp_path, duration=float(np.ceil(t[-1] * 1e3) / 1e3 + 0.05),
                                          boundary=boundary))
    res = tiltri.simulate(s, RefRecorder())
    spline = CubicSpline(t, np.deg2rad(deg), axis=0, bc_type=boundary)
    inside = (res.t > t[0]) & (res.t < t[-1])
    assert inside.sum() > 2000
    ts = res.t[inside]
    scale = np.abs(np.deg2rad(deg)).max()
    np.testing.assert_allclose(res.y_d[inside], spline(ts), rtol=0, atol=1e-12 * scale)
    d1, d2 = spline(ts, 1), spline(ts, 2)
    np.testing.assert_allclose(res.e1[inside], d1, rtol=0, atol=1e-9 * np.abs(d1).max())
    np.testing.assert_allclose(res.e2[inside], d2, rtol=0, atol=1e-9 * np.abs(d2).max())
    # held, at rest, outside the rows
    before, after = res.t <= t[0], res.t >= t[-1]
    np.testing.assert_allclose(res.y_d[before], np.deg2rad(deg[0])[None].repeat(before.sum(), 0), atol=1e-15)
    np.testing.assert_allclose(res.y_d[after], np.deg2rad(deg[-1])[None].repeat(after.sum(), 0), atol=1e-12)
    assert not res.e1[before | after].any() and not res.e2[before | after].any()
    if boundary == "clamped":  # zero rate at both ends
        np.testing.assert_allclose(spline(t[[0, -1]], 1), 0.0, atol=1e-12)


def test_second_derivative_is_continuous_across_the_rows(tmp_path):
    t, deg = uneven_trajectory(60)
    write_csv(tmp_path / "traj.csv", t, deg)
    traj = tiltri.load_scenario(csv_scenario(tmp_path)).trajectory
    c = traj.coef  # (n-1, 3, 4): value, rate and acceleration at the right end of interval i ...
    h = np.diff(traj.t)[:, None]
    end = [((c[..., 0] * h + c[..., 1]) * h + c[..., 2]) * h + c[..., 3],
           (3 * c[..., 0] * h + 2 * c[..., 1]) * h + c[..., 2], 6 * c[..., 0] * h + 2 * c[..., 1]]
    start = [c[..., 3], c[..., 2], 2 * c[..., 1]]  # ... equal those at the left end of interval i + 1
    for a, b in zip(end, start, strict=True):
        np.testing.assert_allclose(a[:-1], b[1:], rtol=1e-9, atol=1e-9 * np.abs(b).max())
    np.testing.assert_allclose(start[0], np.deg2rad(deg[:-1]), atol=1e-15)


def test_a_hundred_thousand_rows_run(tmp_path):
    n = 100_000
    t = np.arange(n) * 2e-4                       # 20 s of rows, 5 per controller sample
    deg = np.stack([5 * np.sin(t), 3 * np.cos(0.7 * t) - 3, 2 * np.sin(0.3 * t)], axis=1)
    write_csv(tmp_path / "traj.csv", t, deg, header="t,phi,theta,psi")
    s = tiltri.load_scenario(csv_scenario(tmp_path, duration=20.0, csv_units="deg"))
    assert len(s.trajectory.t) == n
    res = tiltri.simulate(s, "rastc")
    assert res.status == "completed" and len(res.t) == 20_001
    np.testing.assert_allclose(res.y_d, s.trajectory.spline()(np.minimum(res.t, t[-1])), atol=1e-12)
    assert res.metrics.ise_deg2s < 1.0  # a smooth command is tracked closely


def _smooth_and_staircase(tmp_path):
    """The manoeuvre of scenarios/trajectory.toml through its spline, and the same rows as raw steps."""
    smooth = tiltri.load_scenario(ROOT / "scenarios" / "trajectory.toml")
    rows = smooth.trajectory
    d = paper_dict()
    d["vehicle"]["initial_attitude_deg"] = [0.0, 0.0, 0.0]
    d["command"] = {"step_times_s": [float(x) for x in rows.t[1:]],
                    "values_deg": np.rad2deg(rows.values).tolist()}
    return smooth, tiltri.parse_scenario(d, "staircase")


@pytest.mark.parametrize("law", ["rastc", "smc", "pid"])
def test_a_law_tracks_the_smooth_trajectory_better_than_its_steps(tmp_path, law):
    smooth, stairs = _smooth_and_staircase(tmp_path)
    a, b = tiltri.simulate(smooth, law).metrics, tiltri.simulate(stairs, law).metrics
    assert a.ise_deg2s < 0.2 * b.ise_deg2s, (a.ise_deg2s, b.ise_deg2s)
    assert a.chattering < b.chattering or law == "smc"


def test_trajectory_scenario_numbers():
    res = tiltri.simulate(ROOT / "scenarios" / "trajectory.toml", "rastc")
    assert res.status == "completed"
    assert res.metrics.ise_deg2s == pytest.approx(0.599, rel=0.01)
    assert np.rad2deg(np.abs(res.e1[res.t > 2.0]).max()) < 0.35


# ---- minimum-jerk transitions ----------------------------------------------------------------------

def min_jerk(a, b, t0, T, t):
    s = np.clip((t - t0) / T, 0.0, 1.0)[:, None]
    d = (b - a)[None]
    return (a + d * (10 * s**3 - 15 * s**4 + 6 * s**5), d * (30 * s**2 - 60 * s**3 + 30 * s**4) / T,
            d * (60 * s - 180 * s**2 + 120 * s**3) / T**2)


def min_jerk_scenario(T=1.5, duration=14.0, steps=(10.0,)):
    d = paper_dict()
    d["simulation"]["duration_s"] = duration
    d["command"]["transition"] = "min_jerk"
    d["command"]["transition_s"] = T
    return tiltri.parse_scenario(d, "mj")


def test_min_jerk_against_the_analytic_quintic():
    T = 1.5
    s = min_jerk_scenario(T)
    res = tiltri.simulate(s, RefRecorder())
    a, b = s.command_values
    y, dy, ddy = min_jerk(a, b, 10.0, T, res.t)
    after = res.t > 10.0
    np.testing.assert_allclose(res.y_d[after], y[after], atol=1e-15)
    np.testing.assert_allclose(res.e1[after], dy[after], atol=1e-14)
    np.testing.assert_allclose(res.e2[after], ddy[after], atol=1e-13)
    assert not res.e1[~after].any() and not res.e2[~after].any()
    np.testing.assert_array_equal(res.y_d[~after], np.repeat(a[None], (~after).sum(), 0))
    done = res.t >= 10.0 + T
    np.testing.assert_array_equal(res.y_d[done], np.repeat(b[None], done.sum(), 0))
    assert not res.e1[done].any() and not res.e2[done].any()  # zero end rate and acceleration
    k = np.argmin(np.abs(res.t - (10.0 + T / 2)))  # halfway: half the move at the peak rate 15/8 d/T
    np.testing.assert_allclose(res.y_d[k], (a + b) / 2, atol=1e-15)
    np.testing.assert_allclose(res.e1[k], 1.875 * (b - a) / T, rtol=1e-12)
    # the rate is the numerical derivative of the logged command
    np.testing.assert_allclose(np.gradient(res.y_d[:, 0], res.t)[after & ~done][5:-5], res.e1[after & ~done][5:-5, 0],
                               atol=2e-6)


def test_min_jerk_softens_the_step_for_every_paper_law():
    raw = paper_dict()
    raw["simulation"]["duration_s"] = 14.0
    raw = tiltri.parse_scenario(raw, "raw")
    mj = min_jerk_scenario(1.0)
    for law in tiltri.PAPER_CONTROLLERS:
        a, b = tiltri.simulate(mj, law).metrics, tiltri.simulate(raw, law).metrics
        assert a.ise_deg2s < b.ise_deg2s - 0.5, (law, a.ise_deg2s, b.ise_deg2s)


def test_default_command_is_unchanged(paper_runs):
    """Raw steps stay the default: the paper's runs are those of an explicit transition = "step"."""
    d = paper_dict()
    d["command"]["transition"] = "step"
    res = tiltri.simulate(tiltri.parse_scenario(d, "explicit"), "rastc")
    np.testing.assert_array_equal(res.e1, paper_runs["rastc"].e1)
    np.testing.assert_array_equal(res.u, paper_runs["rastc"].u)


# ---- what is refused ---------------------------------------------------------------------------

@pytest.mark.parametrize("body, where, match", [
    ("t_s,phi_deg,theta_deg,psi_deg\n0,0,0,0\n", "<file>", "at least two rows"),
    ("t_s,phi_deg,theta_deg,psi_deg\n0,0,0,0\n1,0,x,0\n", "row 3, column theta", "finite number"),
    ("t_s,phi_deg,theta_deg,psi_deg\n0,0,0,0\n1,nan,0,0\n", "row 3, column phi", "finite number"),
    ("t_s,phi_deg,theta_deg,psi_deg\n0,0,0,0\n1,0,0,inf\n", "row 3, column psi", "finite number"),
    ("t_s,phi_deg,theta_deg,psi_deg\n0,0,0,0\n1,0,0,0\n1,1,0,0\n", "row 4, column t", "strictly increasing"),
    ("t_s,phi_deg,theta_deg,psi_deg\n0,0,0,0\n2,0,0,0\n1,1,0,0\n", "row 4, column t", "strictly increasing"),
    ("t_s,phi_deg,theta_deg,psi_deg\n0,0,0,0\n1,0,0\n", "row 3", "expected 4"),
    ("t_s,phi_deg,theta_deg,psi_deg\n0,0,0,0\n1,0,95,0\n", "row 3, column theta", r"\(-90, 90\) deg"),
    ("t_s,phi_deg,theta_rad,psi_deg\n0,0,0,0\n1,0,0,0\n", "row 1 (header)", "same unit"),
    ("t_s,phi,theta,psi\n0,0,0,0\n1,0,0,0\n", "row 1 (header)", "unit is not stated"),
    ("time,phi_deg,theta_deg,psi_deg\n0,0,0,0\n1,0,0,0\n", "row 1 (header)", "four columns"),
    ("t_s,roll,theta_deg,psi_deg\n0,0,0,0\n1,0,0,0\n", "row 1 (header)", "expected column 'phi'"),
    ("", "<file>", "is empty"),
])
def test_bad_csv_refused_naming_file_row_column_and_value(tmp_path, body, where, match):
    (tmp_path / "traj.csv").write_text(body)
    path = csv_scenario(tmp_path)
    with pytest.raises(ScenarioError, match=match) as info:
        tiltri.load_scenario(path)
    err = info.value
    assert err.source == str(tmp_path / "traj.csv") and err.field == where
    assert str(path) in str(err)  # the scenario that names the file


def test_header_and_key_units_must_agree(tmp_path):
    write_csv(tmp_path / "traj.csv", [0.0, 1.0], [[0, 0, 0], [1, 1, 1]])
    with pytest.raises(ScenarioError, match="header says 'deg' but command.csv_units = 'rad'"):
        tiltri.load_scenario(csv_scenario(tmp_path, csv_units="rad"))
    (tmp_path / "traj.csv").write_text("t,phi,theta,psi\n0,0,0,0\n1,0.1,0,0\n")
    s = tiltri.load_scenario(csv_scenario(tmp_path, csv_units="rad"))
    np.testing.assert_allclose(s.trajectory.values[1], [0.1, 0, 0])


def test_missing_csv_and_conflicting_keys(tmp_path):
    with pytest.raises(ScenarioError, match=r"command.csv = '.*nowhere.csv': cannot be read") as info:
        tiltri.load_scenario(csv_scenario(tmp_path, "nowhere.csv"))
    assert info.value.source == str(tmp_path / "s.toml")
    write_csv(tmp_path / "traj.csv", [0.0, 1.0], [[0, 0, 0], [1, 1, 1]])
    d = paper_dict()
    d["command"]["csv"] = str(tmp_path / "traj.csv")
    with pytest.raises(ScenarioError, match="either command.csv or command.step_times_s"):
        tiltri.parse_scenario(d, "x.toml")
    with pytest.raises(ScenarioError, match="transitions join set-points"):
        tiltri.load_scenario(csv_scenario(tmp_path, transition="min_jerk", transition_s=1.0))


@pytest.mark.parametrize("command, field, match", [
    ({"transition": "min_jerk"}, "command.transition_s", "required with transition"),
    ({"transition_s": 1.0}, "command.transition_s", "only with transition"),
    ({"transition": "min_jerk", "transition_s": 3.0, "step_times_s": [10.0, 12.0],
      "values_deg": [[0, 0, 0], [1, 1, 1], [2, 2, 2]]}, "command.transition_s", "must not exceed the 2 s"),
    ({"transition": "min_jerk", "transition_s": -1.0}, "command.transition_s", "finite number in"),
    ({"transition": "cubic"}, "command.transition", "'step' or 'min_jerk'"),
    ({"values_deg": []}, "command.values_deg", "at least one row"),
])
def test_bad_transitions_refused(command, field, match):
    d = paper_dict()
    d["command"].update(command)
    with pytest.raises(ScenarioError, match=match) as info:
        tiltri.parse_scenario(d, "x.toml")
    assert info.value.field == field


def test_transitions_exactly_as_long_as_the_gap_are_accepted():
    d = paper_dict()
    d["command"].update({"transition": "min_jerk", "transition_s": 2.0, "step_times_s": [10.0, 12.0],
                         "values_deg": [[0, 0, 0], [1, 1, 1], [2, 2, 2]]})
    d["simulation"]["duration_s"] = 13.0
    assert tiltri.simulate(tiltri.parse_scenario(d, "x.toml"), "rastc").status == "completed"


def test_cli_exit_2_on_a_bad_csv(tmp_path):
    (tmp_path / "traj.csv").write_text("t_s,phi_deg,theta_deg,psi_deg\n0,0,0,0\n1,0,abc,0\n")
    path = csv_scenario(tmp_path)
    p = subprocess.run([sys.executable, "-m", "tiltri.cli", "run", str(path), "--json"], capture_output=True,
                       text=True)
    assert p.returncode == 2
    assert "row 3, column theta = 'abc': must be a finite number" in p.stderr
    record = json.loads(p.stdout)
    assert record["status"] == "error" and record["error"]["file"] == str(tmp_path / "traj.csv")


def test_csv_path_is_relative_to_the_file_that_names_it(tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    write_csv(sub / "traj.csv", [0.0, 1.0], [[0, 0, 0], [1, 1, 1]])
    base = csv_scenario(sub)                       # sub/s.toml names traj.csv, next to it
    top = tmp_path / "top.toml"
    top.write_text(f"extends = {json.dumps(str(base))}\nname = \"top\"\n")
    s = tiltri.load_scenario(top)
    assert s.command.csv == str(sub / "traj.csv")
    np.testing.assert_allclose(s.trajectory.values[1], np.deg2rad([1, 1, 1]))
