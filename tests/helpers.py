"""Helpers shared by the tests: the paper scenario as data, variants of it, the reference config."""

from __future__ import annotations

import contextlib
import copy
import os
import socket
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import tiltri

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper.toml"
#: the laws whose Table 5 outcomes do not depend on what the stack navigates on (the others' gains,
#: tuned on the true state, have the least margin: docs/flight.md)
NAV_ROBUST = ("rastc", "pid", "stsmc", "geometric")


def paper_dict() -> dict:
    """The parsed paper.toml, a fresh copy each call."""
    with open(PAPER, "rb") as fh:
        return tomllib.load(fh)


def scenario_with(**sections) -> tiltri.Scenario:
    """The paper scenario with some entries replaced: scenario_with(simulation={"duration_s": 2.0})."""
    d = paper_dict()
    for section, values in sections.items():
        target = d
        for part in section.split("__"):
            target = target[part]
        target.update(copy.deepcopy(values))
    return tiltri.parse_scenario(d, "test")


def reference_cfg(s: tiltri.Scenario) -> dict:
    """The numpy transcription's configuration for a scenario (read from the validated fields)."""
    c, rbf = s.control, s.control.rbf
    return {
        "duration": s.simulation.duration_s, "plant_dt": s.simulation.plant_step_s,
        "controller_dt": s.simulation.controller_period_s,
        "J": np.array(s.vehicle.inertia_kg_m2), "Z0": np.deg2rad(s.vehicle.initial_attitude_deg),
        "Omega0": np.deg2rad(s.vehicle.initial_rate_deg_s), "zeta0": s.unmodeled_dynamics.initial,
        "K_u": np.array(s.actuator_fault.effectiveness), "tau_f": np.array(s.actuator_fault.bias_torque_n_m),
        "dist_amp": np.array(s.disturbance.amplitude_n_m), "dist_freq": np.array(s.disturbance.frequency_rad_s),
        "dist_phase": np.deg2rad(s.disturbance.phase_deg), "dist_offset": np.array(s.disturbance.offset_n_m),
        "lambda_coef": s.uncertainty.coefficient, "lambda_freq": s.uncertainty.frequency_rad_s,
        "lambda_zeta": s.uncertainty.zeta_coupling,
        "zeta_decay": s.unmodeled_dynamics.decay_1_s, "zeta_gain": s.unmodeled_dynamics.state_gain,
        "zeta_forcing_amp": s.unmodeled_dynamics.forcing_amplitude,
        "zeta_forcing_freq": s.unmodeled_dynamics.forcing_frequency_rad_s,
        "step_times": np.array(s.command.step_times_s), "step_values": np.deg2rad(np.array(s.command.values_deg)),
        "k0": np.array(c.integral_gain_1_s2), "k1": np.array(c.attitude_gain_1_s), "k2": np.array(c.rate_gain_1_s),
        "ups1": c.super_twisting.upsilon1, "ups2": c.super_twisting.upsilon2, "kappa": c.super_twisting.kappa,
        "eps1": c.super_twisting.epsilon1, "gamma_th1": c.super_twisting.gain_leakage_1_s,
        "th1_0": c.super_twisting.initial_gain,
        "Gamma_Theta": rbf.learning_rate, "lambda_Theta": rbf.weight_leakage, "mu": np.array(rbf.centers),
        "sigma": rbf.width, "Theta0": np.full((len(rbf.centers), 3), rbf.initial_weight),
        "gamma0": c.dynamic_signal.decay_1_s, "r0": c.dynamic_signal.initial,
        "eta": np.array(c.smc.switching_gain_rad_s2),
    }


@contextlib.contextmanager
def dask_cluster(workers: int = 2):
    """A real Dask cluster on loopback: a scheduler and ``workers`` one-thread worker processes,
    each its own process as on separate machines; yields the scheduler's address."""
    from distributed import Client

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    addr = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
    procs = [subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                               "--port", str(port), "--no-dashboard"], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        for _ in range(workers):
            procs.append(subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", addr, "--nthreads", "1",
                                           "--nworkers", "1", "--no-dashboard", "--host", "127.0.0.1"], env=env,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with Client(addr, timeout="60s") as client:
            client.wait_for_workers(workers, timeout=120)
            assert len(client.scheduler_info()["workers"]) == workers
        yield addr
    finally:  # a test cluster: 2 s to end gracefully (a worker waits on its gone scheduler), then killed
        for p in reversed(procs):
            p.terminate()
        deadline = time.monotonic() + 2.0
        for p in procs:
            try:
                p.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def sigint_default() -> None:
    """preexec_fn of a child a test interrupts with SIGINT: the signal's default disposition, which
    a test run started in the background (``make test &``: SIGINT ignored) would otherwise pass on."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)
