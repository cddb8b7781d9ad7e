"""`tiltri params`: a PX4 or ArduPilot parameter file as the pid law's [control.pid] block.

The expected gains are worked by hand below from the firmware's defaults, the torque scale and the
inertia; they never call the mapping. Inertia of the paper scenario: J = (0.1, 0.2, 0.1) kg m^2.
"""

from __future__ import annotations

import math
import re
import subprocess
import sys
import tomllib

import pytest

import tiltri
from tiltri.firmware_params import convert, read_params

from helpers import PAPER, ROOT

# PX4 v1.14 defaults (mc_rate_control_params, mc_att_control_params), as QGroundControl exports
# them: vehicle, component, name, value, MAVLink type (9 float, 6 int32). MPC_XY_P and
# SYS_AUTOSTART belong to other modules and are ignored; MC_YAW_TQ_CUTOFF is a rate-controller
# parameter the pid law has no counterpart for.
PX4_DEFAULTS = """\
# Onboard parameters for Vehicle 1
#
# Stack: PX4 Pro
# Vehicle: Multi-Rotor
#
# Vehicle-Id Component-Id Name Value Type
1	1	MC_PITCHRATE_D	0.003000000026077032	9
1	1	MC_PITCHRATE_FF	0.000000000000000000	9
1	1	MC_PITCHRATE_I	0.200000002980232239	9
1	1	MC_PITCHRATE_K	1.000000000000000000	9
1	1	MC_PITCHRATE_MAX	220.000000000000000000	9
1	1	MC_PITCHRATE_P	0.150000005960464478	9
1	1	MC_PITCH_P	6.500000000000000000	9
1	1	MC_PR_INT_LIM	0.300000011920928955	9
1	1	MC_ROLLRATE_D	0.003000000026077032	9
1	1	MC_ROLLRATE_FF	0.000000000000000000	9
1	1	MC_ROLLRATE_I	0.200000002980232239	9
1	1	MC_ROLLRATE_K	1.000000000000000000	9
1	1	MC_ROLLRATE_MAX	220.000000000000000000	9
1	1	MC_ROLLRATE_P	0.150000005960464478	9
1	1	MC_ROLL_P	6.500000000000000000	9
1	1	MC_RR_INT_LIM	0.300000011920928955	9
1	1	MC_YAWRATE_D	0.000000000000000000	9
1	1	MC_YAWRATE_FF	0.000000000000000000	9
1	1	MC_YAWRATE_I	0.100000001490116119	9
1	1	MC_YAWRATE_K	1.000000000000000000	9
1	1	MC_YAWRATE_MAX	200.000000000000000000	9
1	1	MC_YAWRATE_P	0.200000002980232239	9
1	1	MC_YAW_P	2.799999952316284180	9
1	1	MC_YAW_WEIGHT	0.400000005960464478	9
1	1	MC_YR_INT_LIM	0.300000011920928955	9
1	1	MC_YAW_TQ_CUTOFF	2.000000000000000000	9
1	1	IMU_DGYRO_CUTOFF	20.000000000000000000	9
1	1	MPC_XY_P	0.949999988079071045	9
1	1	SYS_AUTOSTART	4001	6
"""

# ArduCopter defaults (AC_AttitudeControl_Multi.h, AC_AttitudeControl.h) in Mission Planner's
# NAME,VALUE form. FLTT and yaw FLTE have no counterpart (named); SMAX 0 is off (silent);
# BATT_MONITOR and INS_GYRO_FILTER belong to other libraries.
ARDUPILOT_DEFAULTS = """\
# ArduCopter defaults
ATC_ANG_RLL_P,4.5
ATC_ANG_PIT_P,4.5
ATC_ANG_YAW_P,4.5
ATC_RAT_RLL_P,0.135
ATC_RAT_RLL_I,0.135
ATC_RAT_RLL_D,0.0036
ATC_RAT_RLL_FF,0
ATC_RAT_RLL_IMAX,0.5
ATC_RAT_RLL_FLTD,20
ATC_RAT_RLL_FLTT,20
ATC_RAT_RLL_FLTE,0
ATC_RAT_RLL_SMAX,0
ATC_RAT_PIT_P,0.135
ATC_RAT_PIT_I,0.135
ATC_RAT_PIT_D,0.0036
ATC_RAT_PIT_FF,0
ATC_RAT_PIT_IMAX,0.5
ATC_RAT_PIT_FLTD,20
ATC_RAT_YAW_P,0.18
ATC_RAT_YAW_I,0.018
ATC_RAT_YAW_D,0
ATC_RAT_YAW_FF,0
ATC_RAT_YAW_IMAX,0.5
ATC_RAT_YAW_FLTE,2.5
ATC_RATE_R_MAX,0
ATC_RATE_P_MAX,0
ATC_RATE_Y_MAX,0
BATT_MONITOR,4
INS_GYRO_FILTER,20
"""


def tiltri_cli(*args):
    return subprocess.run([sys.executable, "-m", "tiltri.cli", *map(str, args)], capture_output=True, text=True)


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def block_of(text: str) -> dict:
    return tomllib.loads(text)["control"]["pid"]


def test_px4_defaults_map_as_worked_by_hand(tmp_path):
    px4 = write(tmp_path, "px4.params", PX4_DEFAULTS)
    proc = tiltri_cli("params", px4, "--scenario", PAPER, "--torque-scale", "2,3,1")
    assert proc.returncode == 0, proc.stderr
    pid = block_of(proc.stdout)
    # tau = (2, 3, 1) N m, J = (0.1, 0.2, 0.1) kg m^2: tau / J = 20, 15, 10 per s^2 per unit torque
    assert pid["attitude_p_1_s"] == pytest.approx([6.5, 6.5, 2.8 / 0.4])  # PX4 divides MC_YAW_P by the weight
    assert pid["attitude_p_1_s"][2] == pytest.approx(7.0, rel=1e-6)
    assert pid["yaw_weight"] == pytest.approx(0.4)
    assert pid["rate_max_rad_s"] == pytest.approx([220 * math.pi / 180, 220 * math.pi / 180, 200 * math.pi / 180])
    assert pid["rate_p_1_s"] == pytest.approx([1 * 0.15 * 2 / 0.1, 1 * 0.15 * 3 / 0.2, 1 * 0.2 * 1 / 0.1])
    assert pid["rate_p_1_s"] == pytest.approx([3.0, 2.25, 2.0], rel=1e-6)
    assert pid["rate_i_1_s2"] == pytest.approx([4.0, 3.0, 1.0], rel=1e-6)     # 0.2*20, 0.2*15, 0.1*10
    assert pid["rate_d"] == pytest.approx([0.06, 0.045, 0.0], rel=1e-6)       # 0.003*20, 0.003*15, 0
    assert pid["rate_ff_1_s"] == [0.0, 0.0, 0.0]
    assert pid["integrator_limit_rad_s2"] == pytest.approx([6.0, 4.5, 3.0], rel=1e-6)  # 0.3 * 20, 15, 10
    assert pid["d_cutoff_hz"] == 20.0
    # the header states the scale, its source, the inertia and the parameters behind each key
    assert "tau [N m]    = roll 2.0, pitch 3.0, yaw 1.0" in proc.stdout and "from --torque-scale" in proc.stdout
    assert "J [kg m^2]   = roll 0.1, pitch 0.2, yaw 0.1" in proc.stdout
    assert re.search(r"^rate_p_1_s = .*# MC_ROLLRATE_K, MC_ROLLRATE_P \| MC_PITCHRATE_K, MC_PITCHRATE_P \|", proc.stdout,
                     re.M)
    # unmapped rate-controller parameter named; other modules' parameters not
    assert "MC_YAW_TQ_CUTOFF = 2" in proc.stderr
    assert "MPC_XY_P" not in proc.stderr and "SYS_AUTOSTART" not in proc.stderr


def test_px4_gain_multiplier_k_scales_p_i_d_but_not_ff(tmp_path):
    px4 = write(tmp_path, "k.params", "1\t1\tMC_ROLLRATE_K\t2.0\t9\n1\t1\tMC_ROLLRATE_FF\t0.1\t9\n")
    pid = convert(px4, PAPER, (2.0, 3.0, 1.0)).block
    assert pid["rate_p_1_s"][0] == pytest.approx(2 * 0.15 * 20)   # K * default P * tau/J
    assert pid["rate_i_1_s2"][0] == pytest.approx(2 * 0.2 * 20)
    assert pid["rate_d"][0] == pytest.approx(2 * 0.003 * 20)
    assert pid["rate_ff_1_s"] == pytest.approx([0.1 * 20, 0.0, 0.0])  # FF without K
    assert "attitude_p_1_s" not in pid  # keys the file sets nothing of are left to the scenario


def test_ardupilot_defaults_map_as_worked_by_hand(tmp_path):
    ap = write(tmp_path, "copter.param", ARDUPILOT_DEFAULTS)
    proc = tiltri_cli("params", ap, "--scenario", PAPER, "--torque-scale", "2,3,1")
    assert proc.returncode == 0, proc.stderr
    pid = block_of(proc.stdout)
    # tau / J = 2/0.1, 3/0.2, 1/0.1 = 20, 15, 10
    assert pid["attitude_p_1_s"] == [4.5, 4.5, 4.5]
    assert pid["yaw_weight"] == 1.0
    assert pid["rate_max_rad_s"] == [0.0, 0.0, 0.0]  # ATC_RATE_*_MAX 0: no limit, as the pid law's 0
    assert pid["rate_p_1_s"] == pytest.approx([0.135 * 20, 0.135 * 15, 0.18 * 10])
    assert pid["rate_p_1_s"] == pytest.approx([2.7, 2.025, 1.8], rel=1e-9)
    assert pid["rate_i_1_s2"] == pytest.approx([2.7, 2.025, 0.18], rel=1e-9)
    assert pid["rate_d"] == pytest.approx([0.072, 0.054, 0.0], rel=1e-9)   # 0.0036*20, 0.0036*15
    assert pid["rate_ff_1_s"] == [0.0, 0.0, 0.0]
    assert pid["integrator_limit_rad_s2"] == pytest.approx([10.0, 7.5, 5.0], rel=1e-9)  # IMAX 0.5 * 20, 15, 10
    assert pid["d_cutoff_hz"] == 20.0
    assert "ArduPilot parameters" in proc.stdout and "ArduPilot .param file" in proc.stdout
    warned = proc.stderr.strip().splitlines()
    assert len(warned) == 1 and "ATC_RAT_RLL_FLTT = 20" in warned[0] and "ATC_RAT_YAW_FLTE = 2.5" in warned[0]
    assert "SMAX" not in warned[0] and "BATT_MONITOR" not in warned[0] and "INS_GYRO_FILTER" not in warned[0]


def test_ardupilot_space_form_and_qgc_export_of_ardupilot_read_alike(tmp_path):
    spaced = write(tmp_path, "a.param", "ATC_RAT_RLL_P   0.2   # tuned\nATC_ANG_RLL_P 6\n")
    qgc = write(tmp_path, "a.params", "1\t1\tATC_RAT_RLL_P\t0.2\t9\n1\t1\tATC_ANG_RLL_P\t6\t9\n")
    a, b = convert(spaced, PAPER, (1.0, 1.0, 1.0)), convert(qgc, PAPER, (1.0, 1.0, 1.0))
    assert read_params(spaced).format == "ArduPilot .param" and read_params(qgc).format == "QGroundControl .params"
    assert a.firmware == b.firmware == "ArduPilot"
    assert a.block == b.block
    assert a.block["rate_p_1_s"][0] == pytest.approx(0.2 * 1 / 0.1) and a.block["attitude_p_1_s"][0] == 6.0


def test_torque_scale_changes_the_rate_gains_proportionally(tmp_path):
    px4 = write(tmp_path, "px4.params", PX4_DEFAULTS)
    one = convert(px4, PAPER, (2.0, 3.0, 1.0)).block
    two = convert(px4, PAPER, (4.0, 6.0, 2.0)).block
    for key in ("rate_p_1_s", "rate_i_1_s2", "rate_d", "integrator_limit_rad_s2"):
        assert two[key] == pytest.approx([2 * x for x in one[key]]), key
    for key in ("attitude_p_1_s", "rate_max_rad_s", "yaw_weight", "d_cutoff_hz"):
        assert two[key] == one[key], key  # not torques: the scale leaves them


def test_airframe_gives_the_torque_scale(tmp_path):
    """Without --torque-scale the Y tricopter's allocator gives the scale. Its roll torque by hand:
    the front rotors sit 0.433 m either side of x; one at full thrust k_f w_max^2, the other at
    k_f w_min^2: 0.433 * 2e-5 * (1000^2 - 100^2) = 8.5734 N m."""
    px4 = write(tmp_path, "px4.params", PX4_DEFAULTS)
    conv = convert(px4)  # the bundled vehicle_base.toml: tricopter_tail, J = (0.1, 0.2, 0.1)
    tau_roll = 0.433 * 2e-5 * (1000.0**2 - 100.0**2)
    assert tau_roll == pytest.approx(8.5734)
    assert conv.torque[0] == pytest.approx(tau_roll, rel=1e-9)
    # pitch: front pair 0.25 m ahead against the tail 0.5 m behind, at most 0.5 (T_max - T_min) = 9.9 N m
    assert 9.8 < conv.torque[1] <= 0.5 * 2e-5 * (1000.0**2 - 100.0**2) + 1e-9
    assert conv.torque[2] > 0  # yaw by the tail's tilt
    assert conv.block["rate_p_1_s"][0] == pytest.approx(0.15 * tau_roll / 0.1, rel=1e-6)
    assert conv.block["rate_p_1_s"][1] == pytest.approx(0.15 * conv.torque[1] / 0.2, rel=1e-6)
    assert "airframe tricopter_tail" in conv.text


def test_the_block_loads_and_flies(tmp_path):
    short = write(tmp_path, "short.toml", f'extends = "{ROOT / "scenarios" / "vehicle_base.toml"}"\n'
                                          "[simulation]\nduration_s = 2.0\n[vehicle]\nfaults = []\n")
    px4 = write(tmp_path, "px4.params", PX4_DEFAULTS)
    out = tmp_path / "flown" / "px4.toml"
    proc = tiltri_cli("params", px4, "--scenario", short, "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == f"wrote {out}"
    assert 'extends = "../short.toml"' in out.read_text()  # relative to the file written
    s = tiltri.load_scenario(out)
    assert s.simulation.duration_s == 2.0
    assert s.control.pid.yaw_weight == pytest.approx(0.4)
    assert tuple(s.control.pid.rate_p_1_s) == pytest.approx(tuple(block_of(out.read_text())["rate_p_1_s"]))
    res = tiltri.simulate(s, "pid")
    assert res.status == "completed"
    assert res.t[-1] == pytest.approx(2.0, abs=2e-3)
    assert math.isfinite(res.metrics.ise_deg2s)
    ran = tiltri_cli("run", out, "--controller", "pid", "--json")
    assert ran.returncode == 0, ran.stderr


def test_paper_plant_without_scale_asks_for_one(tmp_path):
    px4 = write(tmp_path, "px4.params", PX4_DEFAULTS)
    proc = tiltri_cli("params", px4, "--scenario", PAPER)
    assert proc.returncode == 2
    assert "control.torque_limit_n_m" in proc.stderr and "--torque-scale" in proc.stderr


def test_paper_plant_takes_its_torque_limit(tmp_path):
    limited = write(tmp_path, "limited.toml", f'extends = "{PAPER}"\n[control]\ntorque_limit_n_m = [2.0, 3.0, 1.0]\n')
    px4 = write(tmp_path, "px4.params", PX4_DEFAULTS)
    conv = convert(px4, limited)
    assert conv.torque == (2.0, 3.0, 1.0)
    assert conv.block["rate_p_1_s"] == pytest.approx([3.0, 2.25, 2.0], rel=1e-6)
    assert "control.torque_limit_n_m of the scenario" in conv.text


@pytest.mark.parametrize("text, named", [
    ("1\t1\tMC_ROLLRATE_P\t-0.1\t9\n", ["MC_ROLLRATE_P = -0.1", "control.pid.rate_p_1_s[0] = -2", "[0, inf)"]),
    ("MC_YAW_WEIGHT,1.5\n", ["MC_YAW_WEIGHT = 1.5", "control.pid.yaw_weight = 1.5", "[0, 1]"]),
    ("ATC_RAT_PIT_IMAX,-1\n", ["ATC_RAT_PIT_IMAX = -1", "control.pid.integrator_limit_rad_s2[1] = -15", "[0, inf)"]),
    ("ATC_RAT_YAW_P,nan\n", ["ATC_RAT_YAW_P = nan", "control.pid.rate_p_1_s[2]", "[0, inf)"]),
    ("IMU_DGYRO_CUTOFF,600\n", ["IMU_DGYRO_CUTOFF = 600", "Nyquist frequency 500 Hz"]),
])
def test_out_of_range_values_exit_2_naming_the_parameter(tmp_path, text, named):
    path = write(tmp_path, "bad.param", text)
    proc = tiltri_cli("params", path, "--scenario", PAPER, "--torque-scale", "2,3,1")
    assert proc.returncode == 2 and proc.stdout == ""
    line = proc.stderr.strip()
    assert line.startswith(f"error: {path}: ") and "\n" not in line
    for part in named:
        assert part in line, (part, line)


@pytest.mark.parametrize("text, named", [
    ("# a comment\nhello world again\n", ["line 2 = 'hello world again'", "neither"]),
    ("MC_ROLL_P,6.5\n1\t1\tMC_PITCH_P\t6.5\t9\n", ["line 2", "ArduPilot .param"]),
    ("MC_ROLL_P,fast\n", ["line 1: MC_ROLL_P = 'fast'", "must be a number"]),
    ("MC_ROLL_P,6.5\nMC_ROLL_P,7\n", ["line 2: MC_ROLL_P = 7.0", "first on line 1"]),
    ("# nothing\n\n", ["holds no parameter"]),
    ("BATT_MONITOR,4\nMPC_XY_P,0.95\n", ["none of PX4's (MC_*) or ArduPilot's (ATC_*)"]),
    ("MC_ROLL_P,6.5\nATC_ANG_RLL_P,4.5\n", ["both PX4's (MC_*) and ArduPilot's (ATC_*)"]),
])
def test_malformed_or_unknown_files_exit_2_naming_the_line(tmp_path, text, named):
    path = write(tmp_path, "bad.param", text)
    proc = tiltri_cli("params", path, "--torque-scale", "1,1,1")
    assert proc.returncode == 2 and proc.stdout == ""
    for part in named:
        assert part in proc.stderr, (part, proc.stderr)
    assert str(path) in proc.stderr


def test_bad_options_exit_2_before_any_work(tmp_path):
    px4 = write(tmp_path, "px4.params", PX4_DEFAULTS)
    for scale in ("1,2", "1,0,1", "a,b,c"):
        proc = tiltri_cli("params", px4, "--torque-scale", scale)
        assert proc.returncode == 2 and "--torque-scale" in proc.stderr, scale
    proc = tiltri_cli("params", px4, "--out", px4 / "x.toml")  # under a file
    assert proc.returncode == 2 and "--out" in proc.stderr and "not a folder" in proc.stderr
    proc = tiltri_cli("params", tmp_path / "missing.params")
    assert proc.returncode == 2 and "cannot be read" in proc.stderr
