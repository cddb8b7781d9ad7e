"""A controller written in Python runs through the same C loop."""

from __future__ import annotations

import numpy as np
import pytest

import tiltri
from reference import numpy_loop as ref

from helpers import reference_cfg, scenario_with


class PD:
    """u = J (-Kp e1 - Kd Omega): a plain attitude PD law, written in Python."""

    def __init__(self, J, kp=(400.0, 400.0, 400.0), kd=(40.0, 40.0, 40.0)):
        self.J, self.kp, self.kd = np.asarray(J), np.asarray(kp), np.asarray(kd)

    def init(self):
        return None

    def step(self, state, meas, ref_, dt):
        e1 = meas.Z - ref_.yd
        u = self.J * (-self.kp * e1 - self.kd * meas.Omega)
        return state, tiltri.ControlOutput(u=u, e1=e1)


class NumpyRASTC:
    """RASTC assembled from the numpy transcription's equations: explicit state in, state out."""

    def __init__(self, cfg):
        self.cfg = cfg

    def init(self):
        c = self.cfg
        return dict(e0=np.zeros(3), th1=c["th1_0"], zint=np.zeros(3), Theta=c["Theta0"].copy(), r=c["r0"])

    def step(self, s, meas, r_, dt):
        c, Z, Om = self.cfg, meas.Z, meas.Omega
        e1 = ref.tracking_error(Z, r_.yd)
        w, x2c = ref.virtual_control(c, Z, s["e0"], e1, r_.yd_dot)
        e2 = Om - x2c
        x2c_dot = ref.virtual_control_rate(c, Z, Om, w, e1, r_.yd_dot, r_.yd_ddot)
        f, g = ref.f_and_g(c, Om)
        phi = ref.rbf(c, Z, Om, e2, s["r"])
        chi1, chi2 = ref.super_twisting_terms(c, e2)
        th2 = ref.th2_algebraic(c, s["th1"])
        v = s["th1"] * chi1 + s["zint"]
        RinvT_e1 = ref.rot_R_inv(Z).T @ e1
        u = c["J"] * (-v - c["k2"] * e2 - RinvT_e1 - f + x2c_dot) - s["Theta"].T @ phi - 0.25 * g * e2
        new = dict(e0=s["e0"] + dt * e1, th1=s["th1"] + dt * ref.th1_rate(c, s["th1"], chi1, chi2),
                   zint=s["zint"] + dt * th2 * chi2, Theta=s["Theta"] + dt * ref.theta_rate(c, s["Theta"], phi, g, e2),
                   r=s["r"] + dt * ref.r_rate(c, s["r"], Z, Om))
        return new, tiltri.ControlOutput(u=u, e1=e1, e2=e2, v=v, th1_hat=s["th1"], th2_hat=th2, r=s["r"])


def test_pd_law_in_python_tracks_the_paper_command(paper):
    res = tiltri.simulate(paper, PD(paper.vehicle.inertia_kg_m2))
    assert res.status == "completed" and res.controller == "PD"
    assert len(res.t) == 20001
    settled = ((res.t >= 5) & (res.t <= 10)) | (res.t >= 15)
    # no integral action: the bias fault and the disturbance leave about a degree of error
    assert np.rad2deg(np.max(np.abs(res.e1[settled]))) < 1.5
    # a PD law without integral action or compensation is worse than RASTC on this scenario
    assert res.metrics.ise_rad2s > tiltri.simulate(paper, "rastc").metrics.ise_rad2s


def test_python_rastc_through_the_loop_equals_the_c_law():
    s = scenario_with(simulation={"duration_s": 1.0})
    py = tiltri.simulate(s, NumpyRASTC(reference_cfg(s)))
    c = tiltri.simulate(s, "rastc")
    for name in ("Z", "Omega", "u", "e2", "v", "th1_hat", "r"):
        np.testing.assert_allclose(getattr(py, name), getattr(c, name), rtol=1e-9,
                                   atol=1e-9 * np.max(np.abs(getattr(c, name))), err_msg=name)


def test_python_controller_exception_propagates(paper):
    class Broken(PD):
        def step(self, state, meas, ref_, dt):
            raise ZeroDivisionError("bad law")

    with pytest.raises(ZeroDivisionError, match="bad law"):
        tiltri.simulate(paper, Broken(paper.vehicle.inertia_kg_m2))


def test_python_controller_divergence_is_reported(paper):
    class Runaway(PD):
        def step(self, state, meas, ref_, dt):
            return state, np.array([1e200, 0.0, 0.0])

    res = tiltri.simulate(paper, Runaway(paper.vehicle.inertia_kg_m2))
    assert res.status == "diverged"
    assert res.t_stop == 0.0  # 1e200 N m: the very first step blows up; x_stop is the last finite state
    assert np.all(np.isfinite(res.x_stop)) and "roll_rate" in res.nonfinite
    assert "t = " in res.diverged_message and "phi=" in res.diverged_message
    assert np.isnan(res.metrics.ise_rad2s)  # no indices for a run that stopped early


def test_example_prints_the_pd_and_rastc_indices(capsys, paper):
    import runpy
    from helpers import ROOT

    runpy.run_path(str(ROOT / "examples" / "python_pd.py"), run_name="__main__")
    lines = capsys.readouterr().out.splitlines()
    assert [ln.split(":")[0].strip() for ln in lines] == ["PD", "rastc"]
    printed = [float(ln.split("=")[1].split()[0]) for ln in lines]
    # the example's PD law has the gains of the PD class above: its ISE is that run's, and RASTC's is Table 1's
    expected_pd = tiltri.simulate(paper, PD(paper.model_inertia)).metrics.ise_deg2s
    assert printed == [pytest.approx(expected_pd, abs=5e-4), pytest.approx(7.033, abs=5e-4)]
    assert all(ln.endswith("(completed)") for ln in lines)


_BROKEN_LAWS = '''
import numpy as np


class Raises:
    def init(self):
        return 0

    def step(self, state, meas, ref, dt):
        if state >= 3:
            raise ZeroDivisionError("bad law")
        return state + 1, np.zeros(3)


class WrongShape:
    def init(self):
        return None

    def step(self, state, meas, ref, dt):
        return state, np.zeros(2)


def raises(scenario):
    return Raises()


def wrong_shape(scenario):
    return WrongShape()
'''


@pytest.mark.parametrize("attr, said", [
    ("raises", "the user law's step raised ZeroDivisionError: bad law (in the step of "),
    ("wrong_shape", "the user law's step returned u of shape (2,) (must be (3,)): [0. 0.]")])
def test_a_user_law_that_raises_or_breaks_the_protocol_is_one_line_and_exit_2(tmp_path, attr, said):
    import json
    import subprocess
    import sys

    from helpers import PAPER

    law = tmp_path / "broken.py"
    law.write_text(_BROKEN_LAWS)
    spec = f"{law}:{attr}"
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "run", str(PAPER), "--controller", spec],
                          capture_output=True, text=True)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert said in proc.stderr and spec in proc.stderr
    if attr == "raises":
        assert "at t = 0.003 s" in proc.stderr  # the fourth sample
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "run", str(PAPER), "--controller", spec, "--json"],
                          capture_output=True, text=True)
    record = json.loads(proc.stdout)
    assert proc.returncode == 2 and record["status"] == "error" and said in record["error"]["message"]
