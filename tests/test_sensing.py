"""Sensing in the loop: the simulated IMU and heading sensor, the gyro low-pass and the attitude
estimator between the plant and the law (docs/sensing.md)."""

from __future__ import annotations

import copy

import numpy as np
import pytest

import tiltri
from tiltri import ScenarioError

from helpers import paper_dict


def with_sensing(duration: float = 20.0, **sections) -> tiltri.Scenario:
    d = paper_dict()
    d["simulation"]["duration_s"] = duration
    d.update(copy.deepcopy(sections))
    return tiltri.parse_scenario(d, "sensing.toml")


@pytest.mark.parametrize("law", tiltri.PAPER_CONTROLLERS)
def test_ideal_sensors_are_bit_identical_to_perfect_sensing(paper_runs, law):
    res = tiltri.simulate(with_sensing(sensors={"seed": 5}), law)
    ref = paper_runs[law]
    for name in ("Z", "Omega", "u", "e1", "e2", "th1_hat", "r"):
        np.testing.assert_array_equal(getattr(res, name), getattr(ref, name))
    np.testing.assert_array_equal(res.gyro, ref.Omega)
    np.testing.assert_array_equal(res.attitude_estimate, ref.Z)


@pytest.mark.parametrize("delay", [1, 3, 7])
def test_a_delay_of_k_samples_shifts_the_measurement_by_exactly_k(delay):
    res = tiltri.simulate(with_sensing(2.0, sensors={"gyro": {"delay_samples": delay}}), "rastc_nocuc")
    np.testing.assert_array_equal(res.gyro[delay:], res.Omega[:-delay])
    np.testing.assert_array_equal(res.gyro[:delay], np.repeat(res.Omega[:1], delay, axis=0))


def test_gyro_noise_has_the_density_of_the_datasheet():
    """Per-sample standard deviation N sqrt(f_s), N = 0.005 deg/s/sqrt(Hz) at 1 kHz (MPU-6000 class)."""
    res = tiltri.simulate(with_sensing(20.0, sensors={"preset": "mpu6000", "seed": 11}), "rastc")
    err = res.gyro - res.Omega
    sigma = np.deg2rad(0.005) * np.sqrt(1000.0)
    np.testing.assert_allclose(err.std(axis=0), sigma, rtol=0.02)
    assert abs(np.corrcoef(err[1:, 0], err[:-1, 0])[0, 1]) < 0.03  # white
    acc = tiltri.simulate(with_sensing(2.0, sensors={"preset": "icm42688p"}), "rastc")
    assert acc.status == "completed"


def test_the_same_seed_gives_the_same_run_and_another_seed_another():
    a = tiltri.simulate(with_sensing(1.0, sensors={"preset": "mpu6000", "seed": 1}), "smc")
    b = tiltri.simulate(with_sensing(1.0, sensors={"preset": "mpu6000", "seed": 1}), "smc")
    c = tiltri.simulate(with_sensing(1.0, sensors={"preset": "mpu6000", "seed": 2}), "smc")
    np.testing.assert_array_equal(a.u, b.u)
    assert np.max(np.abs(a.gyro - c.gyro)) > 1e-4


def test_a_gyro_bias_is_learnt_by_the_estimator():
    """1 deg/s on every axis: without the estimator the laws see it; with it, the bias-corrected rate
    returns to the truth and the attitude estimate stays within a tenth of a degree."""
    sensors = {"gyro": {"bias_deg_s": [1.0, 1.0, 1.0]}}
    raw = tiltri.simulate(with_sensing(sensors=sensors), "rastc")
    est = tiltri.simulate(with_sensing(sensors=sensors, estimator={"k_p_1_s": 1.0, "k_i_1_s2": 0.3}), "rastc")
    late = est.t >= 15.0
    np.testing.assert_allclose(raw.gyro - raw.Omega, np.deg2rad(1.0), atol=1e-12)
    assert np.rad2deg(np.max(np.abs(est.attitude_estimate[late] - est.Z[late]))) < 0.1
    assert est.status == raw.status == "completed"


@pytest.mark.parametrize("sections,field,fragment", [
    ({"sensors": {"gyro": {"noise_density_deg_s_sqrthz": -1.0}}}, "sensors.gyro.noise_density_deg_s_sqrthz",
     "[0, inf)"),
    ({"sensors": {"gyro": {"delay_samples": 33}}}, "sensors.gyro.delay_samples", "32"),
    ({"sensors": {"preset": "bmi088"}}, "sensors.preset", "icm42688p, mpu6000"),
    ({"sensors": {"accel": {"scale_error": [0.0, -1.0, 0.0]}}}, "sensors.accel.scale_error[1]", "(-1, inf)"),
    ({"sensors": {"heading": {"period_samples": 0}}}, "sensors.heading.period_samples", "1"),
    ({"sensors": {"gyro_cutoff_hz": -5.0}}, "sensors.gyro_cutoff_hz", "[0, inf)"),
    ({"estimator": {"k_p_1_s": 0.0, "k_i_1_s2": 0.2}}, "estimator", "k_p_1_s must be positive"),
])
def test_bad_sensing_input_names_the_field(sections, field, fragment):
    with pytest.raises(ScenarioError) as info:
        with_sensing(**sections)
    assert info.value.field == field and fragment in str(info.value)


@pytest.mark.parametrize("section,table", [("sensors.gyro", "tt_gyro_params"), ("sensors.accel", "tt_accel_params"),
                                           ("sensors.heading", "tt_heading_params"), ("sensors", "tt_lpf_params")])
def test_every_sensing_key_is_a_row_of_the_core_tables(section, table):
    """The [sensors] block is built from the core's tables: each keyed row is a key with its
    default (in the key's unit) and nothing else is, bar the scenario's own preset, name and seed."""
    from tiltri._core import TABLES
    from tiltri.scenario import Sensors

    rows = {m.key.rsplit(".", 1)[1]: m for m in TABLES[table].members if m.param and m.key}
    model = Sensors if section == "sensors" else Sensors.model_fields[section.split(".")[1]].annotation
    own = {"preset", "name", "seed", "gyro", "accel", "heading", "gnss", "baro", "mag"} if section == "sensors" else set()
    assert set(model.model_fields) - own == set(rows)
    for key, m in rows.items():
        default = np.asarray(model.model_fields[key].default, dtype=float) * m.key_scale
        want = np.asarray(m.default, dtype=float)
        np.testing.assert_allclose(default, want[0] if default.ndim == 0 else np.broadcast_to(want, default.shape),
                                   rtol=1e-15)


def test_each_campaign_sample_draws_its_own_sensor_seed_from_seed_and_index(tmp_path):
    from helpers import PAPER
    from tiltri.campaign import load_campaign, run_campaign, read_results, sample_seed

    (tmp_path / "noisy.toml").write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = 0.5\n'
                                         '[sensors]\npreset = "mpu6000"\nseed = 1\n')
    path = tmp_path / "c.toml"
    path.write_text('name = "noisy"\nbase = "noisy.toml"\ncontrollers = ["smc"]\nsamples = 4\nseed = 9\n'
                    'chunk_size = 2\n[[parameter]]\npath = "uncertainty.coefficient"\ndistribution = "uniform"\n'
                    'low = 1.9\nhigh = 2.1\n')
    plan = load_campaign(path)
    seeds = [plan.sample(i)[1].sensors.seed for i in range(4)]
    assert seeds == [sample_seed(9, i) for i in range(4)] and len(set(seeds)) == 4
    a, b = tmp_path / "a", tmp_path / "b"
    run_campaign(plan, a, workers=1, progress=False, report=False)
    run_campaign(load_campaign(path), b, workers=2, progress=False, report=False)
    assert read_results(a).to_pandas().equals(read_results(b).to_pandas())  # NaN where an index does not apply
    # the chattering of each sample is that of its own noise: a direct run with that seed (the
    # campaign's runs are the batch engine's: a batch of it alone exactly, a one-world run to rounding)
    s1 = plan.sample(1)[1]
    got = read_results(a).to_pylist()[1]["chattering"]
    assert got == tiltri.run_metrics_batch([s1], "smc")[0][0].chattering
    assert got == pytest.approx(tiltri.run_metrics(s1, "smc")[0].chattering, rel=1e-12, abs=0.0)


class _PD:
    def init(self):
        return None

    def step(self, state, meas, ref, dt):
        return state, np.array([0.1, 0.2, 0.1]) * (-100.0 * (meas.Z - ref.yd) - 20.0 * meas.Omega)


class _PDOneLate(_PD):
    """The same law, its torque applied one sample late by the law itself (the first one twice)."""

    def init(self):
        return None

    def step(self, state, meas, ref, dt):
        _, u = super().step(None, meas, ref, dt)
        return u, (u if state is None else state)


def test_a_computation_delay_applies_each_torque_one_sample_late():
    d = paper_dict()
    d["simulation"]["duration_s"] = 2.0
    manual = tiltri.simulate(tiltri.parse_scenario(copy.deepcopy(d)), _PDOneLate())
    d["simulation"]["computation_delay"] = True
    delayed = tiltri.simulate(tiltri.parse_scenario(d), _PD())
    np.testing.assert_array_equal(delayed.Z, manual.Z)
    np.testing.assert_array_equal(delayed.Omega, manual.Omega)
    prompt = tiltri.simulate(tiltri.parse_scenario({**d, "simulation": {**d["simulation"],
                                                                           "computation_delay": False}}), _PD())
    assert np.max(np.abs(prompt.Z - delayed.Z)) > 1e-6


def test_the_cli_refuses_bad_sensing_with_exit_2_naming_the_field(tmp_path):
    import subprocess
    import sys

    from helpers import PAPER

    bad = tmp_path / "bad.toml"
    bad.write_text(f'extends = "{PAPER}"\n[sensors.gyro]\ndelay_samples = 40\n')
    proc = subprocess.run([sys.executable, "-m", "tiltri.cli", "run", str(bad)], capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert f"{bad}: sensors.gyro.delay_samples = 40" in proc.stderr and "32" in proc.stderr
