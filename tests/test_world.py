"""The world around the rotor-level vehicle (tt_vehicle.h, tt_wind.h): rotor and body drag, the
rotors' angular momentum and the wind. The C core against the numpy transcription of the
headers' equations (tests/reference/numpy_vehicle.py, (E17)-(E27)), and analytic results and
invariants of the physics: terminal speed, gyroscopic and spin-up torques, conservation of
angular momentum, the Dryden statistics, the gust's shape, the accelerometer's reading."""

from __future__ import annotations

import copy
import ctypes as C

import numpy as np
import pytest

import tiltri
from reference import numpy_vehicle as nv
from tiltri import _core

from test_vehicle import AIRFRAMES, _PD, _numpy_commands, vehicle_dict

CORE = _core.load()
LIB = C.CDLL(str(CORE.path))  # a handle of its own: the signatures below stay local to these tests
for _name, _res, _args in (
        ("tt_rng_normal", C.c_double, [C.c_uint64, C.c_uint64, C.c_uint64]),
        ("tt_wind_reset", None, [C.c_void_p, C.c_double, C.c_void_p]),
        ("tt_wind_now", None, [C.c_void_p, C.c_void_p, C.c_void_p]),
        ("tt_wind_advance", None, [C.c_void_p, C.c_void_p]),
        ("tt_wind_dryden", None, [C.c_void_p, C.c_void_p, C.c_void_p]),
        ("tt_vehicle_deriv", None, [C.c_void_p] * 6),
        ("tt_abi_sizeof", C.c_ulong, [C.c_char_p])):
    getattr(LIB, _name).restype, getattr(LIB, _name).argtypes = _res, _args
WindParams = CORE.T.by_c_name["tt_wind_params"]
_START = C.CFUNCTYPE(None, C.c_void_p, C.c_double, C.c_void_p)
_STEP = C.CFUNCTYPE(C.c_int, C.c_void_p, C.c_void_p, C.c_long, C.c_double, C.c_void_p, C.c_void_p)
_TRUTH = C.CFUNCTYPE(None, C.c_void_p, C.c_void_p, C.c_void_p, C.c_void_p)

FT = 0.3048
QUIET = {"disturbance": {"amplitude_n_m": [0.0, 0.0, 0.0]},
         "uncertainty": {"coefficient": 0.0, "zeta_coupling": 0.0},
         "unmodeled_dynamics": {"state_gain": 0.0, "forcing_amplitude": 0.0}}
# the state of the core's vehicle (tt_vehicle.h): [Z, Omega, zeta | p, v | w | alpha]
CZ, COM, CP, CV, CW, CA = slice(0, 3), slice(3, 6), slice(7, 10), slice(10, 13), slice(13, 16), slice(16, 19)
NX = CORE.plants["vehicle"].nx  # the core's vehicle state (the battery's state of charge last)


def rng_normal(seed: int, stream: int, k: int) -> float:
    """The counter-based normal of (E26), from the core (tt_rng.h)."""
    return LIB.tt_rng_normal(seed, stream, k)


def world_dict(airframe: str, world: dict | None, frame: dict | None = None, ideal: bool = False,
               **sections) -> dict:
    """A vehicle scenario with airframe overrides (the drag and inertia coefficients) and a [world]."""
    d = vehicle_dict(airframe, ideal, **sections)
    # the presets carry drag and inertia coefficients: every test states its own (0 unless given)
    zero = {"rotor_drag_n_s2_m": 0.0, "body_drag_area_m2": [0.0, 0.0, 0.0], "rotor_inertia_kg_m2": 0.0}
    d["vehicle"]["airframe"] = {"preset": airframe, **zero, **copy.deepcopy(frame or {})}
    if world is not None:
        d["world"] = copy.deepcopy(world)
    return d


def to_numpy_state(x0: np.ndarray) -> np.ndarray:
    """The core's state order to the transcription's [p, v, Z, Omega, zeta, w, alpha (, soc)]."""
    return np.concatenate([x0[CP], x0[CV], x0[CZ], x0[COM], [x0[6]], x0[CW], x0[CA], x0[19:20]])


class Plant:
    """The core's vehicle model driven directly: start, step, truth and the derivative."""

    def __init__(self, s: tiltri.Scenario):
        self.model = CORE.plants["vehicle"]
        self.p = _core.vehicle_params(s)
        self.work = (C.c_double * ((self.model.work_size + 7) // 8))()
        self.exo = (C.c_double * 5)()  # tt_plant_exo: no disturbance, no uncertainty
        self.h = s.simulation.plant_step_s
        self.start()

    def start(self):
        _START(self.model.start)(C.addressof(self.p), self.h, C.addressof(self.work))

    def deriv(self, x, u) -> np.ndarray:
        x, u, dx = np.ascontiguousarray(x, float), np.ascontiguousarray(u, float), np.zeros(NX)
        LIB.tt_vehicle_deriv(C.addressof(self.p), C.addressof(self.work), C.addressof(self.exo),
                             x.ctypes.data, u.ctypes.data, dx.ctypes.data)
        return dx

    def run(self, x0, u, n) -> np.ndarray:
        """States after 0..n plant steps with input u held."""
        x, u = np.array(x0, dtype=float), np.ascontiguousarray(u, float)
        out, step = np.zeros((n + 1, NX)), _STEP(self.model.step)
        out[0] = x
        for i in range(n):
            assert step(C.addressof(self.p), C.addressof(self.work), i, self.h, u.ctypes.data, x.ctypes.data) == 0
            out[i + 1] = x
        return out

    def specific_force(self, x) -> np.ndarray:
        tr = _core.Truth()
        x = np.ascontiguousarray(x, float)
        _TRUTH(self.model.truth)(C.addressof(self.p), C.addressof(self.work), x.ctypes.data, C.addressof(tr))
        return np.array(tr.specific_force)


def wind_params(mean=(0.0, 0.0, 0.0), w20=0.0, altitude=10.0, speed=5.0, seed=0, gusts=()) -> C.Structure:
    p = WindParams()
    p.mean[:] = tuple(mean)
    p.w20, p.altitude, p.speed, p.seed, p.n_gusts = w20, altitude, speed, seed, len(gusts)
    for j, (start, duration, peak) in enumerate(gusts):
        p.gust_start[j], p.gust_duration[j], p.gust_peak[j][:] = start, duration, tuple(peak)
    return p


def core_wind(p: C.Structure, h: float, n: int) -> np.ndarray:
    """The core's wind block (tt_wind_reset, tt_wind_now, tt_wind_advance): w(t_k), k = 0..n-1."""
    state = (C.c_double * ((LIB.tt_abi_sizeof(b"tt_wind_state") + 7) // 8))()
    out = np.zeros((n, 3))
    pp, ss, base, now, advance = C.addressof(p), C.addressof(state), out.ctypes.data, LIB.tt_wind_now, \
        LIB.tt_wind_advance
    LIB.tt_wind_reset(pp, h, ss)
    for k in range(n):
        now(pp, ss, base + 24 * k)
        advance(pp, ss)
    return out


# ----------------------------------------------------------------------- C core against numpy
WORLD_FRAME = {"rotor_drag_n_s2_m": 1.0e-4, "body_drag_area_m2": [0.02, 0.03, 0.06], "rotor_inertia_kg_m2": 6.0e-5}
WORLD = {"drag": True, "rotor_inertia": True, "air_density_kg_m3": 1.2,
         "wind": {"mean_ned_m_s": [3.0, -2.0, 0.5], "turbulence_w20_m_s": 7.7, "turbulence_altitude_m": 10.0,
                  "turbulence_speed_m_s": 3.6, "seed": 7,
                  "gusts": [{"start_s": 0.4, "duration_s": 0.5, "peak_ned_m_s": [0.0, 2.0, -1.0]}]}}


def numpy_world(frame: dict, world: dict) -> dict:
    """The transcription's world settings, from the same literal values as the scenario."""
    w = world.get("wind", {})
    return {"drag": world.get("drag", False), "rotor_inertia": world.get("rotor_inertia", False),
            "rho": world.get("air_density_kg_m3", 1.225), "k_h": frame.get("rotor_drag_n_s2_m", 0.0),
            "cda": np.array(frame.get("body_drag_area_m2", [0.0, 0.0, 0.0])),
            "J_r": frame.get("rotor_inertia_kg_m2", 0.0),
            "wind": {"mean": w.get("mean_ned_m_s", [0.0, 0.0, 0.0]), "w20": w.get("turbulence_w20_m_s", 0.0),
                     "altitude": w.get("turbulence_altitude_m", 10.0), "speed": w.get("turbulence_speed_m_s", 5.0),
                     "seed": w.get("seed", 0), "normal": rng_normal,
                     "gusts": [{"start": g["start_s"], "duration": g["duration_s"], "peak": g["peak_ned_m_s"]}
                               for g in w.get("gusts", [])]}}


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_core_world_matches_the_numpy_transcription(airframe):
    """Every world term on, in a mean wind with turbulence and a gust, paper uncertainty on, a
    closed loop with non-ideal actuators: the core's run is the transcription's to 1e-9."""
    d = world_dict(airframe, WORLD, WORLD_FRAME, simulation={"duration_s": 1.0},
                   command={"step_times_s": [0.5], "values_deg": [[2.0, -1.0, 1.5], [-1.0, 2.0, -2.0]]})
    s = tiltri.parse_scenario(d)
    res = tiltri.simulate(s, _PD())
    assert res.status == "completed" and res.saturated.max() == 0.0
    u = {k: np.array(v) for k, v in nv.PAPER_UNCERTAINTY.items()}
    cfg = nv.vehicle_cfg(airframe, duration=1.0, **u, **numpy_world(WORLD_FRAME, WORLD))
    cfg["x0"] = to_numpy_state(s.initial_state)
    ref = nv.simulate_vehicle(cfg, _numpy_commands(cfg, s))
    x = ref["x"]
    pairs = {"Z": x[:, nv.ZE], "Omega": x[:, nv.OM], "zeta": x[:, nv.ZETA], "position": x[:, nv.P],
             "velocity": x[:, nv.V], "rotor_speed": x[:, nv.W], "tilt": x[:, nv.ALPHA], "wind": ref["wind"],
             "airspeed": np.linalg.norm(x[:, nv.V] - ref["wind"], axis=1)}
    errors = {}
    for name, want in pairs.items():
        have = getattr(res, name)
        errors[name] = np.max(np.abs(have - want)) / max(np.max(np.abs(want)), 1e-12)
    assert max(errors.values()) < 1e-9, (airframe, errors)
    # the terms are large enough to matter: the same loop without them is far from it
    d_off = world_dict(airframe, None, WORLD_FRAME, simulation={"duration_s": 1.0}, command=d["command"])
    off = tiltri.simulate(tiltri.parse_scenario(d_off), _PD())
    assert np.max(np.abs(off.Omega - res.Omega)) > 1e-2 and np.max(np.abs(off.velocity - res.velocity)) > 0.1
    turbulence = res.wind - np.array(WORLD["wind"]["mean_ned_m_s"])
    assert np.std(turbulence[res.t < 0.4], axis=0).min() > 0.05  # turbulence before the gust, on every axis


# ----------------------------------------------------------------------- the battery and the ground against numpy
#: a small pack part-charged, and motors whose top speed KV V lies just above the hover speed:
#: the loop's commands reach it (the clip of (E31) is active)
BATTERY_PACK = {"cells": 6, "capacity_ah": 0.5, "resistance_ohm": 0.04, "initial_soc": 0.6, "avionics_current_a": 0.7}
BATTERY_MOTOR = {"motor_kv_rpm_v": 300.0, "motor_efficiency": 0.75}


def numpy_battery(pack: dict, motor: dict) -> dict:
    """The transcription's pack and motor settings, from the same literal values as the scenario."""
    return {"battery": True, "cells": pack["cells"], "capacity": pack["capacity_ah"],
            "resistance": pack["resistance_ohm"], "soc0": pack["initial_soc"], "i_aux": pack["avionics_current_a"],
            "kv": motor["motor_kv_rpm_v"], "eta_m": motor["motor_efficiency"]}


def relative_errors(res, pairs: dict) -> dict:
    return {name: np.max(np.abs(getattr(res, name) - want)) / max(np.max(np.abs(want)), 1e-12)
            for name, want in pairs.items()}


@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_core_battery_matches_the_numpy_transcription(airframe):
    """The battery on with every other world term (drag, rotor inertia, a turbulent gusty wind),
    paper uncertainty, a closed loop: the core's run, its state of charge and its logged pack
    voltage, pack current and motor currents are the transcription's (E28)-(E31) to 1e-9, with
    the top speed KV V clipping the commands during the run."""
    world = {**copy.deepcopy(WORLD), "battery": True}
    frame = {**WORLD_FRAME, **BATTERY_MOTOR}
    d = world_dict(airframe, world, frame, simulation={"duration_s": 1.0},
                   command={"step_times_s": [0.5], "values_deg": [[2.0, -1.0, 1.5], [-1.0, 2.0, -2.0]]})
    d["vehicle"]["battery"] = dict(BATTERY_PACK)
    s = tiltri.parse_scenario(d)
    assert s.initial_state[19] == BATTERY_PACK["initial_soc"]
    res = tiltri.simulate(s, _PD())
    assert res.status == "completed"
    u = {k: np.array(v) for k, v in nv.PAPER_UNCERTAINTY.items()}
    cfg = nv.vehicle_cfg(airframe, duration=1.0, **u, **numpy_world(WORLD_FRAME, WORLD),
                         **numpy_battery(BATTERY_PACK, BATTERY_MOTOR))
    cfg["x0"] = to_numpy_state(s.initial_state)
    ref = nv.simulate_vehicle(cfg, _numpy_commands(cfg, s))
    assert ref["status"] == "completed"
    x = ref["x"]
    errors = relative_errors(res, {
        "Z": x[:, nv.ZE], "Omega": x[:, nv.OM], "position": x[:, nv.P], "velocity": x[:, nv.V],
        "rotor_speed": x[:, nv.W], "tilt": x[:, nv.ALPHA], "battery_soc": x[:, nv.SOC],
        "battery_voltage": ref["voltage"], "battery_current": ref["current"], "motor_current": ref["motor_current"]})
    print(airframe, {k: f"{v:.2e}" for k, v in errors.items()})
    assert max(errors.values()) < 1e-9, (airframe, errors)
    # the pack does work: the voltage sags by R I (2.5 V at 63 A) below the open-circuit curve, and
    # 3.4 % of the charge goes in 1 s
    sag = np.array([nv.open_circuit_voltage(cfg, q) for q in res.battery_soc]) - res.battery_voltage
    np.testing.assert_allclose(sag, BATTERY_PACK["resistance_ohm"] * res.battery_current, rtol=1e-12)
    assert sag.min() > 2.0
    assert 0.03 < 0.6 - res.battery_soc[-1] < 0.04 and np.all(np.diff(res.battery_soc) < 0)
    # the clip is active: the commands rise above KV V (by more than 5 rad/s) over many samples,
    # and the rotors, which follow the clipped command, reach the top speed
    over = ref["wc"].max(axis=1) - ref["top"]
    assert ref["top"].max() < cfg["w_max"] and over.max() > 5.0 and np.sum(over > 0) >= 20, over.max()
    top = 300.0 * np.pi / 30.0 * res.battery_voltage
    np.testing.assert_allclose(ref["top"], top, rtol=1e-12)
    assert np.max(res.rotor_speed - top[:, None]) > -0.5
    # and the same run without the clip is another run: the limit matters
    cfg_free = {**cfg, "kv": 1.0e6}
    free = nv.simulate_vehicle(cfg_free, _numpy_commands(cfg_free, s))["x"]
    assert np.max(np.abs(free[:, nv.W] - x[:, nv.W])) > 5.0


@pytest.mark.parametrize("airframe,ground,faults,status", [
    # every rotor without effect from t = 0: a free fall through the wind's drag onto a plane 5 m down
    ("tilt_all", 5.0, [0, 1, 2], "crashed"),
    # a thrust that assumes 4 % less mass: the vehicle settles onto a plane 5 cm down, slow and level
    ("tilt_front", 0.05, [], "landed"),
])
def test_core_ground_matches_the_numpy_transcription(airframe, ground, faults, status):
    """(E32): the run ends at the plant step whose end state is at or below the plane, with the
    core's stop time, status and contact state those of the transcription."""
    world = {**copy.deepcopy(WORLD), "ground": True, "ground_height_m": ground}
    d = world_dict(airframe, world, WORLD_FRAME, simulation={"duration_s": 3.0},
                   command={"step_times_s": [], "values_deg": [[0.0, 0.0, 0.0]]}, **QUIET)
    d["vehicle"]["initial_attitude_deg"] = [0.0, 0.0, 0.0]
    d["vehicle"]["faults"] = [{"time_s": 0.0, "rotor": k, "effectiveness": 0.0} for k in faults]
    if faults:  # the thrust command stays at the hover's (no altitude feedback): no command saturates
        d["vehicle"]["altitude"] = {"kp_1_s2": 0.0, "kd_1_s": 0.0}
    else:
        d["control"]["model_mass_kg"] = 2.4
    s = tiltri.parse_scenario(d)
    res = tiltri.simulate(s, _PD())
    assert res.saturated.max() == 0.0  # the allocations of core and transcription are the same
    cfg = nv.vehicle_cfg(airframe, duration=3.0, **numpy_world(WORLD_FRAME, WORLD), ground=True,
                         ground_height=ground, faults=[{"type": "rotor", "rotor": k, "eta": 0.0, "onset": 0.0}
                                                       for k in faults])
    cfg["x0"] = to_numpy_state(s.initial_state)
    ref = nv.simulate_vehicle(cfg, _numpy_commands(cfg, s))
    print(airframe, res.status, res.t_stop, ref["status"], ref["t_stop"])
    assert res.status == ref["status"] == status
    assert res.t_stop == pytest.approx(ref["t_stop"], abs=1e-12) and 0.5 < ref["t_stop"] < 3.0
    x_stop = to_numpy_state(np.asarray(res.x_stop)[:20])
    np.testing.assert_allclose(x_stop, ref["x_stop"], rtol=0, atol=1e-9 * np.max(np.abs(ref["x_stop"])))
    assert ref["x_stop"][nv.P][2] >= ground > ref["x"][-1, nv.P][2]  # on the plane; the log before it
    assert len(res.t) == len(ref["t"])
    errors = relative_errors(res, {"position": ref["x"][:, nv.P], "Z": ref["x"][:, nv.ZE]})
    assert max(errors.values()) < 1e-9, errors


# ----------------------------------------------------------------------- terminal speed
M, G = 2.5, nv.G0
TILT = np.deg2rad(10.0)


KP_ALT = 4.0  # vehicle.altitude.kp_1_s2 of the vehicle scenarios: T = m (g + kp z + kd v_z) / (cos phi cos theta)


@pytest.mark.parametrize("airframe,frame,closed_form,z_end", [
    # isotropic body drag C_dA: D_b = -rho/2 C_dA |u| u is horizontal in NED; T cos(theta) = m g,
    # T sin(theta) = rho/2 C_dA V^2; the altitude loop's feed-forward is exact: z -> 0
    ("tilt_all", {"body_drag_area_m2": [0.5, 0.5, 0.5]},
     lambda: np.sqrt(2.0 * M * G * np.tan(TILT) / (1.225 * 0.5)), 0.0),
    # rotor drag alone (k_m = 0: the trim is three equal thrusts at tilt 0): D lies in the rotor
    # plane, k_h W V cos(theta) = m g sin(theta) across the thrust axis, T = m g cos(theta) along it,
    # W = sum w_i = 3 sqrt(T / (3 k_f)); the altitude loop settles where g + kp z = g cos^2(theta)
    ("tilt_front", {"rotor_drag_n_s2_m": 5.0e-4, "k_m_n_m_s2": 0.0},
     lambda: M * G * np.tan(TILT) / (5.0e-4 * 3.0 * np.sqrt(M * G * np.cos(TILT) / (3.0 * 2.0e-5))),
     -G * np.sin(TILT) ** 2 / KP_ALT),
])
def test_a_tilted_vehicle_reaches_the_terminal_speed_of_its_drag(airframe, frame, closed_form, z_end):
    """Held at 10 deg nose down with altitude held, the vehicle accelerates north until the drag
    balances the horizontal part of the thrust."""
    d = world_dict(airframe, {"drag": True}, frame, ideal=True, simulation={"duration_s": 20.0},
                   command={"step_times_s": [], "values_deg": [[0.0, -10.0, 0.0]]}, **QUIET)
    d["vehicle"]["initial_attitude_deg"] = [0.0, 0.0, 0.0]
    s = tiltri.parse_scenario(d)
    assert s.vehicle.altitude.kp_1_s2 == KP_ALT
    res = tiltri.simulate(s, _PD())
    assert res.status == "completed"
    V = closed_form()
    v_end = res.velocity[-1]
    print(f"terminal speed {v_end[0]:.6f} m/s, closed form {V:.6f} m/s, ratio {v_end[0] / V:.6f}")
    assert abs(v_end[0] / V - 1.0) < 2e-3, (v_end, V)  # the transient has decayed by e^-7 and more
    assert abs(v_end[1]) < 1e-6 * V and abs(v_end[2]) < 1e-4 * V  # straight north, altitude held
    assert abs(res.position[-1, 2] - z_end) < 1e-3, (res.position[-1], z_end)
    assert np.max(np.abs(res.Z[-1] - [0.0, -TILT, 0.0])) < 1e-6  # at the commanded tilt: no drag moment
    assert np.all(np.diff(res.velocity[res.t > 2.0, 0]) > 0)  # approached from below
    np.testing.assert_allclose(res.airspeed[-1], np.linalg.norm(v_end), rtol=1e-15)  # still air


# ----------------------------------------------------------------------- the rotors' inertia
J_R = 1.0e-4
JB = np.array([0.1, 0.2, 0.1])  # the vehicle's inertia (paper.toml)


def inertia_plant(ideal: bool = False) -> Plant:
    """tilt_front with rotor inertia J_R switched on (drag off), no disturbance or uncertainty."""
    s = tiltri.parse_scenario(world_dict("tilt_front", {"rotor_inertia": True}, {"rotor_inertia_kg_m2": J_R},
                                         ideal=ideal, **QUIET))
    assert np.array_equal(s.vehicle.inertia_kg_m2, JB)
    return Plant(s)


def rotor_torque(plant: Plant, x, u) -> np.ndarray:
    """J (Omega_dot with rotor inertia - Omega_dot without): the torque of the rotors' momentum."""
    plant.p.rotor_inertia = 1
    on = plant.deriv(x, u)
    plant.p.rotor_inertia = 0
    off = plant.deriv(x, u)
    plant.p.rotor_inertia = 1
    assert np.array_equal(on[CW], off[CW]) and np.array_equal(on[CA], off[CA])
    return JB * (on[COM] - off[COM]), on


def state(Omega=(0.0, 0.0, 0.0), w=(600.0, 600.0, 600.0), alpha=(0.0, 0.0, 0.0)) -> np.ndarray:
    x = np.zeros(NX)
    x[COM], x[CW], x[CA] = Omega, w, alpha
    return x


def test_the_gyroscopic_torque_of_the_spinning_rotors_is_minus_omega_cross_h():
    """Rotors at tilt 0 (axes -z body), spins s = (+1, -1, +1), speeds steady, a pitch rate q:
    h = -J_r (w1 - w2 + w3) e_z, and -Omega x h = q J_r (w1 - w2 + w3) e_x: a nose-up pitch rate
    with the net rotor momentum pointing up rolls the vehicle right."""
    plant = inertia_plant()
    w, q = np.array([600.0, 650.0, 700.0]), 2.0
    x = state(Omega=(0.0, q, 0.0), w=w)
    tau, dx = rotor_torque(plant, x, np.concatenate([w, [0.0, 0.0, 0.0]]))  # commands = state: no spin-up
    assert np.array_equal(dx[CW], np.zeros(3)) and np.array_equal(dx[CA], np.zeros(3))
    expected = q * J_R * (w[0] - w[1] + w[2])  # 0.13 N m
    np.testing.assert_allclose(tau, [expected, 0.0, 0.0], rtol=1e-12, atol=1e-15)
    assert tau[0] > 0.1
    # a yaw rate along h turns nothing; a roll rate p gives -p J_r S e_y (nose down for p > 0)
    tau, _ = rotor_torque(plant, state(Omega=(0.0, 0.0, 3.0), w=w), np.concatenate([w, np.zeros(3)]))
    np.testing.assert_allclose(tau, 0.0, atol=1e-15)
    tau, _ = rotor_torque(plant, state(Omega=(1.5, 0.0, 0.0), w=w), np.concatenate([w, np.zeros(3)]))
    np.testing.assert_allclose(tau, [0.0, -1.5 * J_R * (w[0] - w[1] + w[2]), 0.0], rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("rotor,command,rate", [
    (0, 700.0, 100.0 / 0.0125),   # rotor 0 (s = +1) speeding up with tau_up
    (1, 700.0, 100.0 / 0.0125),   # rotor 1 (s = -1): the opposite reaction
    (2, 500.0, -100.0 / 0.025),   # rotor 2 (s = +1) slowing down with tau_down
])
def test_the_spin_up_reaction_is_minus_j_r_s_w_dot_a(rotor, command, rate):
    """At rest, one motor accelerating its rotor about a_i = -z body: the body turns the other way,
    tau = -J_r s_i w_dot_i a_i = J_r s_i w_dot_i e_z."""
    plant = inertia_plant()
    wc = np.full(3, 600.0)
    wc[rotor] = command
    tau, dx = rotor_torque(plant, state(), np.concatenate([wc, np.zeros(3)]))
    w_dot = np.zeros(3)
    w_dot[rotor] = rate
    np.testing.assert_allclose(dx[CW], w_dot, rtol=1e-15)  # the motor law of tt_vehicle.h
    spin = (1.0, -1.0, 1.0)[rotor]
    np.testing.assert_allclose(tau, [0.0, 0.0, J_R * spin * rate], rtol=1e-12, atol=1e-15)
    assert abs(tau[2]) >= 0.4


def test_a_tilting_rotor_reacts_with_minus_j_r_s_w_a_dot():
    """tilt_front's rotor 0 (hinge -y, so a_dot = alpha_dot e_x at tilt 0) tilting forward at
    alpha_dot = 0.1 rad / tau_servo = 5 rad/s: tau = -J_r s_0 w_0 alpha_dot e_x."""
    plant = inertia_plant()
    w = np.full(3, 600.0)
    tau, dx = rotor_torque(plant, state(w=w), np.concatenate([w, [0.1, 0.0, 0.0]]))
    np.testing.assert_allclose(dx[CA], [5.0, 0.0, 0.0], rtol=1e-15)
    np.testing.assert_allclose(tau, [-J_R * 600.0 * 5.0, 0.0, 0.0], rtol=1e-12, atol=1e-15)


def test_with_spinning_rotors_and_no_thrust_the_angular_momentum_is_conserved():
    """Rotors at fixed speeds with zero effectiveness (no thrust, no reaction torque), the body
    tumbling: the total angular momentum R_nb (J Omega + h) is constant in NED and the body's
    kinetic energy too (-Omega x h does no work), while the motion differs from the one without
    rotor inertia: the torque has the size and sign of the physics."""
    plant = inertia_plant(ideal=True)
    p = plant.p
    p.n_faults, p.fault_t[0] = 1, 0.0
    p.fault_eta[0][:] = (0.0, 0.0, 0.0)
    w = np.array([600.0, 550.0, 650.0])
    x0 = state(Omega=(1.0, 0.5, -0.3), w=w, alpha=(0.2, -0.1, 0.0))
    X = plant.run(x0, np.zeros(6), 2000)
    plant.p.rotor_inertia = 0
    plant.start()
    X_off = plant.run(x0, np.zeros(6), 2000)
    cfg = nv._prepare(nv.vehicle_cfg("tilt_front", J_r=J_R))
    h = nv.rotor_momentum(cfg, w, x0[CA])
    assert np.linalg.norm(h) > 0.05  # comparable with |J Omega| = 0.14
    L = np.array([nv.rot_nb(x[CZ]) @ (JB * x[COM] + h) for x in X])
    ke = 0.5 * np.sum(JB * X[:, COM] ** 2, axis=1)
    assert np.max(np.abs(L - L[0])) < 1e-10 * np.linalg.norm(L[0])
    assert np.max(np.abs(ke / ke[0] - 1.0)) < 1e-10
    assert np.max(np.abs(X[:, COM] - X_off[:, COM])) > 0.3
    L_off = np.array([nv.rot_nb(x[CZ]) @ (JB * x[COM] + h) for x in X_off])  # h is not conserved without the term
    assert np.max(np.abs(L_off - L_off[0])) > 0.01


# ----------------------------------------------------------------------- Dryden turbulence
def mil_dryden(altitude: float, w20: float) -> tuple[np.ndarray, np.ndarray]:
    """MIL-F-8785C low altitude, written out here: (L_u, L_v, L_w) [m], (sigma_u, sigma_v, sigma_w)."""
    h = altitude / FT
    L_u = h / (0.177 + 0.000823 * h) ** 1.2 * FT
    sigma_w = 0.1 * w20
    sigma_u = sigma_w / (0.177 + 0.000823 * h) ** 0.4
    return np.array([L_u, L_u, altitude]), np.array([sigma_u, sigma_u, sigma_w])


def autocorrelation(y: np.ndarray, n_lags: int) -> np.ndarray:
    """rho(k), k = 0..n_lags-1, of a zero-mean series (FFT, the biased estimate)."""
    f = np.fft.rfft(y, 2 * len(y))
    r = np.fft.irfft(f * np.conj(f))[:n_lags]
    return r / r[0]


def first_crossing(r: np.ndarray, level: float, h: float) -> float:
    """The lag [s] at which rho first falls below level, linearly interpolated."""
    k = int(np.argmax(r < level))
    assert k > 0
    return h * (k - 1 + (r[k - 1] - level) / (r[k - 1] - r[k]))


def test_the_core_dryden_scales_are_the_mil_formulas():
    for altitude in (3.048, 10.0, 60.0, 304.8):
        L, sigma = (C.c_double * 3)(), (C.c_double * 3)()
        LIB.tt_wind_dryden(C.addressof(wind_params(w20=15.4, altitude=altitude)), C.addressof(L), C.addressof(sigma))
        L_mil, s_mil = mil_dryden(altitude, 15.4)
        np.testing.assert_allclose(np.array(L), L_mil, rtol=1e-14)
        np.testing.assert_allclose(np.array(sigma), s_mil, rtol=1e-14)
    np.testing.assert_allclose(mil_dryden(304.8, 15.4)[0], 304.8, rtol=1e-12)  # at 1000 ft every L is h


@pytest.mark.parametrize("altitude,components", [(10.0, (0, 1)), (60.0, (2,))])
def test_dryden_turbulence_has_the_mil_intensities_and_scale_lengths(altitude, components):
    """A long run of the core's wind block (the exact discretisation at a step of about tau / 12):
    the standard deviations within 5 % of the MIL formulas, and the scale lengths within 10 %:
    u from R_u(tau_u) = e^-1 sigma_u^2; v and w from the first zero of R_v at lag 2 L / V, and
    from R_v(L / V) = e^-1 sigma^2 / 2, where R_v is four times steeper (over seeds 0-11 the
    spread of the zero-crossing estimate is 3 %, of the others 0.8 %; of sigma 0.6 %)."""
    V, w20 = 20.0, 15.4
    L, sigma = mil_dryden(altitude, w20)
    tau_fast = min(L[q] for q in components) / V
    h, n = tau_fast / 12.0, 500_000  # 40000 scale times of the component checked for L
    wind = core_wind(wind_params(mean=(V, 0.0, 0.0), w20=w20, altitude=altitude, speed=V, seed=11), h, n)
    turb = wind - [V, 0.0, 0.0]  # u north (along the mean wind), v east, w down
    ratios = np.sqrt(np.mean(turb ** 2, axis=0)) / sigma
    print(f"altitude {altitude} m: sigma ratios u, v, w {np.round(ratios, 4)}")
    assert np.all(np.abs(ratios - 1.0) < 0.05), ratios
    for q in components:
        tau = L[q] / V
        r = autocorrelation(turb[:, q], int(3 * tau / h))
        lags = [first_crossing(r, np.exp(-1.0), h)] if q == 0 else \
            [first_crossing(r, 0.0, h) / 2.0, first_crossing(r, 0.5 * np.exp(-1.0), h)]
        for lag in lags:
            print(f"  {'uvw'[q]}: L {L[q]:.2f} m, from the autocorrelation {lag * V:.2f} m, ratio {lag * V / L[q]:.4f}")
            assert abs(lag * V / L[q] - 1.0) < 0.10, ("uvw"[q], lag * V, L[q])
    assert np.abs(np.mean(turb, axis=0)).max() < 0.05 * sigma.max()  # zero mean


def test_the_dryden_realisation_has_the_dryden_autocorrelation():
    """The transcription's (E24): C e^{A t} P C' is sigma^2 (1 - xi / (2 L)) e^{-xi / L} at
    xi = V t, and sigma^2 e^{-xi / L} for u; (E25): Van Loan's Q_h is the integral of its
    definition (Simpson on 101 points) and Phi = e^{A h}."""
    L, sigma, V = 40.0, 1.7, 8.0
    tau = L / V
    for order in (1, 2):
        A, B, Cm, P = nv.dryden_realisation(order, tau, sigma)
        for t in (0.0, 0.3 * tau, tau, 2.0 * tau, 3.5 * tau):
            R = Cm @ nv.scipy.linalg.expm(A * t) @ P @ Cm
            xi = V * t
            want = sigma**2 * np.exp(-xi / L) * (1.0 if order == 1 else 1.0 - xi / (2.0 * L))
            assert abs(R - want) < 1e-12 * sigma**2, (order, t, R, want)
        h = 0.37 * tau
        Phi, Q = nv.van_loan(A, B, h)
        s = np.linspace(0.0, h, 101)
        f = np.array([nv.scipy.linalg.expm(A * si) @ B @ B.T @ nv.scipy.linalg.expm(A.T * si) for si in s])
        simpson = (s[1] - s[0]) / 3.0 * (f[0] + f[-1] + 4.0 * f[1:-1:2].sum(0) + 2.0 * f[2:-1:2].sum(0))
        np.testing.assert_allclose(Q, simpson, rtol=1e-8)  # Simpson's own error: 1e-9
        np.testing.assert_allclose(Phi, nv.scipy.linalg.expm(A * h), rtol=1e-14)
        np.testing.assert_allclose(Phi @ P @ Phi.T + Q, P, rtol=1e-12)  # the stationary state stays stationary


def test_the_core_wind_is_the_transcription_at_any_step():
    """The core's wind block against (E22)-(E27), a step well below and one above the time constants."""
    for h, n in ((0.001, 3000), (0.7, 400)):
        w = dict(mean=(-2.0, 4.0, 0.3), w20=23.2, altitude=25.0, speed=4.5, seed=123456789)
        gusts = [(0.5, 1.2, (1.0, -1.0, 2.0)), (1.0, 0.4, (0.0, 3.0, 0.0))]
        have = core_wind(wind_params(**w, gusts=gusts), h, n)
        want = nv.wind_series({**w, "normal": rng_normal,
                               "gusts": [{"start": a, "duration": b, "peak": c} for a, b, c in gusts]}, h, n)
        assert np.max(np.abs(have - want)) < 1e-12 * np.max(np.abs(want)), h


def test_same_seed_same_wind_another_seed_another_wind():
    p = dict(mean=(5.0, 0.0, 0.0), w20=7.7, altitude=10.0, speed=5.0)
    a = core_wind(wind_params(**p, seed=3), 0.01, 5000)
    b = core_wind(wind_params(**p, seed=3), 0.01, 5000)
    c = core_wind(wind_params(**p, seed=4), 0.01, 5000)
    assert np.array_equal(a, b)
    assert np.min(np.max(np.abs(a - c), axis=0)) > 0.5  # every component differs, by much more than rounding
    # and through a vehicle run: the same seed gives the same logged wind whatever the law does
    world = {"drag": True, "wind": {"mean_ned_m_s": [5.0, 0.0, 0.0], "turbulence_w20_m_s": 7.7, "seed": 3}}
    d = world_dict("tilt_all", world, {"body_drag_area_m2": [0.02, 0.02, 0.04]}, simulation={"duration_s": 0.5})
    r1 = tiltri.simulate(tiltri.parse_scenario(d), _PD())
    r2 = tiltri.simulate(tiltri.parse_scenario(d), "pid")
    assert np.array_equal(r1.wind, r2.wind)
    assert np.array_equal(r1.wind, core_wind(wind_params(**p, seed=3), 0.001, 501))  # at the plant step
    assert np.max(np.abs(r1.velocity - r2.velocity)) > 0  # the vehicles did differ


def test_a_gust_has_its_one_minus_cosine_shape_and_peaks_at_mid_gust():
    start, duration, peak, h = 1.0, 2.0, np.array([0.0, 3.0, -1.5]), 0.01
    wind = core_wind(wind_params(mean=(1.0, 2.0, 0.0), gusts=[(start, duration, peak)]), h, 401)
    t = np.arange(401) * h
    g = wind - [1.0, 2.0, 0.0]
    inside = (t >= start) & (t <= start + duration)
    shape = 0.5 * (1.0 - np.cos(2.0 * np.pi * (t - start) / duration))
    np.testing.assert_allclose(g[inside], shape[inside, None] * peak, rtol=0, atol=1e-14)
    assert np.array_equal(g[~inside], np.zeros((np.sum(~inside), 3)))  # nothing before or after
    k = int(np.argmax(g[:, 1]))
    assert t[k] == pytest.approx(start + duration / 2, abs=1e-12)
    np.testing.assert_allclose(g[k], peak, rtol=0, atol=1e-14)  # the peak at mid-gust
    np.testing.assert_allclose(g[inside][::-1], g[inside], atol=1e-14)  # symmetric about it
    # a vehicle in that gust: its run before the gust is that of the still air, after it differs
    gusty = {"drag": True, "wind": {"gusts": [{"start_s": 0.3, "duration_s": 0.4, "peak_ned_m_s": [0.0, 3.0, 0.0]}]}}
    frame = {"body_drag_area_m2": [0.05, 0.05, 0.1], "rotor_drag_n_s2_m": 1e-4}
    a, b = (tiltri.simulate(tiltri.parse_scenario(world_dict("tilt_all", world, frame, simulation={"duration_s": 1.0})),
                            _PD()) for world in (gusty, {"drag": True}))
    before = a.t <= 0.3
    np.testing.assert_array_equal(a.velocity[before], b.velocity[before])
    assert a.velocity[-1, 1] - b.velocity[-1, 1] > 0.01  # pushed east, the way the gust blows
    np.testing.assert_allclose(a.wind[:, 1], 3.0 * np.where((a.t >= 0.3) & (a.t <= 0.7),
                               0.5 * (1 - np.cos(2 * np.pi * (a.t - 0.3) / 0.4)), 0.0), atol=1e-14)


# ----------------------------------------------------------------------- switched off; the accelerometer
@pytest.mark.parametrize("airframe", AIRFRAMES)
def test_a_world_with_every_term_off_is_bit_identical_to_no_world(airframe):
    """[world] with drag = false and rotor_inertia = false, coefficients and a turbulent, gusty wind
    given: the run is bit for bit that without [world], which logs no wind."""
    base = dict(simulation={"duration_s": 1.0},
                command={"step_times_s": [0.5], "values_deg": [[2.0, -1.0, 1.5], [-1.0, 2.0, -2.0]]})
    off = {"drag": False, "rotor_inertia": False, "air_density_kg_m3": 1.0, "wind": copy.deepcopy(WORLD["wind"])}
    a = tiltri.simulate(tiltri.parse_scenario(world_dict(airframe, None, WORLD_FRAME, **base)), _PD())
    with pytest.warns(tiltri.ScenarioWarning, match="the wind acts through the drag, and world.drag is off"):
        s_off = tiltri.parse_scenario(world_dict(airframe, off, WORLD_FRAME, **base))
    b = tiltri.simulate(s_off, _PD())
    assert a.status == b.status == "completed"
    for name in ("Z", "Omega", "zeta", "u", "position", "velocity", "rotor_speed", "tilt", "thrust", "wrench",
                 "wrench_cmd", "alloc_error", "saturated"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.wind is None and a.airspeed is None
    assert np.array_equal(b.wind, np.zeros_like(b.wind))  # the wind acts through the drag: none without it
    np.testing.assert_array_equal(b.airspeed, np.linalg.norm(b.velocity, axis=1))
    # each switch alone does change the run
    for switch in ("drag", "rotor_inertia"):
        one = {"drag": False, "rotor_inertia": False, switch: True}
        c = tiltri.simulate(tiltri.parse_scenario(world_dict(airframe, one, WORLD_FRAME, **base)), _PD())
        assert np.max(np.abs(c.Omega - a.Omega)) > 1e-6, switch


def test_the_accelerometer_reads_the_drag():
    """The truth the sensors read (tt_truth.specific_force, which sensing.c passes to the
    accelerometer): level at the hover trim of tilt_all with k_m = 0 (three equal thrusts along
    -z body, tilts 0), moving north at
    4 m/s through still air, the specific force has the drag's horizontal part,
    f_x = -(k_h sum w_i 4 + rho/2 C_dA,x 16) / m; without drag it has none; at rest in a 4 m/s
    south wind it reads the same (only the air-relative velocity counts)."""
    k_h, cda = 2.0e-4, [0.05, 0.07, 0.1]
    frame = {"rotor_drag_n_s2_m": k_h, "body_drag_area_m2": cda, "k_m_n_m_s2": 0.0}
    w, alpha = nv.allocate(nv.vehicle_cfg("tilt_all", k_m=0.0), [M * G, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(alpha, 0.0, atol=1e-12)
    np.testing.assert_allclose(w, np.sqrt(M * G / (3.0 * 2.0e-5)), rtol=1e-12)
    x = state(w=w, alpha=alpha)
    x[CV] = [4.0, 0.0, 0.0]
    drag = Plant(tiltri.parse_scenario(world_dict("tilt_all", {"drag": True}, frame, **QUIET)))
    still = Plant(tiltri.parse_scenario(world_dict("tilt_all", {"drag": False}, frame, **QUIET)))
    south = Plant(tiltri.parse_scenario(world_dict("tilt_all", {"drag": True, "wind": {"mean_ned_m_s": [-4.0, 0, 0]}},
                                                   frame, **QUIET)))
    f = drag.specific_force(x)
    f_x = -(k_h * np.sum(np.abs(w)) * 4.0 + 0.5 * 1.225 * cda[0] * 16.0) / M
    assert f_x < -0.1
    np.testing.assert_allclose(f[:2], [f_x, 0.0], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(f[2], -G, rtol=1e-12)  # the thrust balances gravity; no vertical drag
    f_still = still.specific_force(x)
    np.testing.assert_allclose(f_still, [0.0, 0.0, -G], rtol=1e-12, atol=1e-12)
    x_rest = x.copy()
    x_rest[CV] = 0.0
    np.testing.assert_allclose(south.specific_force(x_rest), f, rtol=1e-14, atol=1e-15)
    # the transcription's (E21) agrees
    cfg = nv.vehicle_cfg("tilt_all", k_m=0.0, drag=True, k_h=k_h, cda=np.array(cda))
    np.testing.assert_allclose(nv.specific_force(cfg, to_numpy_state(x)), f, rtol=1e-13, atol=1e-14)
    # and the wind acts on the body through the drag alone: with drag off, a wind changes nothing
    with pytest.warns(tiltri.ScenarioWarning, match="world.drag is off"):
        calm = Plant(tiltri.parse_scenario(world_dict("tilt_all", {"drag": False,
                                                                   "wind": {"mean_ned_m_s": [-4.0, 0, 0]}},
                                                      frame, **QUIET)))
    assert np.array_equal(calm.specific_force(x), f_still)
