"""The world around the rotor-level vehicle (tt_vehicle.h, tt_wind.h): rotor and body drag, the
rotors' angular momentum and the wind. The C core against the numpy transcription of the
headers' equations (tests/reference/numpy_vehicle.py, (E17)-(E27))."""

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


def rng_normal(seed: int, stream: int, k: int) -> float:
    """The counter-based normal of (E26), from the core (tt_rng.h)."""
    return LIB.tt_rng_normal(seed, stream, k)


def world_dict(airframe: str, world: dict | None, frame: dict | None = None, ideal: bool = False,
               **sections) -> dict:
    """A vehicle scenario with airframe overrides (the drag and inertia coefficients) and a [world]."""
    d = vehicle_dict(airframe, ideal, **sections)
    d["vehicle"]["airframe"] = {"preset": airframe, **copy.deepcopy(frame or {})}
    if world is not None:
        d["world"] = copy.deepcopy(world)
    return d


def to_numpy_state(x0: np.ndarray) -> np.ndarray:
    """The core's state order to the transcription's [p, v, Z, Omega, zeta, w, alpha]."""
    return np.concatenate([x0[CP], x0[CV], x0[CZ], x0[COM], [x0[6]], x0[CW], x0[CA]])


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
        x, u, dx = np.ascontiguousarray(x, float), np.ascontiguousarray(u, float), np.zeros(19)
        LIB.tt_vehicle_deriv(C.addressof(self.p), C.addressof(self.work), C.addressof(self.exo),
                             x.ctypes.data, u.ctypes.data, dx.ctypes.data)
        return dx

    def run(self, x0, u, n) -> np.ndarray:
        """States after 0..n plant steps with input u held."""
        x, u = np.array(x0, dtype=float), np.ascontiguousarray(u, float)
        out, step = np.zeros((n + 1, 19)), _STEP(self.model.step)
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

