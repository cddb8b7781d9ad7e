"""A PD attitude law written in Python, run through tiltri's C loop on the paper scenario.

    .venv/bin/python examples/python_pd.py
"""

from pathlib import Path

import numpy as np

import tiltri


class PD:
    """u = J (-Kp e1 - Kd Omega); explicit state (none here) in and out, like the C laws."""

    def __init__(self, J, kp=400.0, kd=40.0):
        self.J, self.kp, self.kd = np.asarray(J), kp, kd

    def init(self):
        return None

    def step(self, state, meas, ref, dt):
        e1 = meas.Z - ref.yd
        return state, tiltri.ControlOutput(u=self.J * (-self.kp * e1 - self.kd * meas.Omega), e1=e1)


def main():
    scenario = tiltri.load_scenario(Path(__file__).resolve().parents[1] / "scenarios" / "paper.toml")
    for law in (PD(scenario.model_inertia), "rastc"):
        res = tiltri.simulate(scenario, law)
        print(f"{res.controller:>6}: ISE = {res.metrics.ise_deg2s:8.3f} deg^2 s ({res.status})")


if __name__ == "__main__":
    main()
