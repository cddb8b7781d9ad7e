"""The battery behind the rotors and the ground under the vehicle ([world] battery and ground,
tt_vehicle.h): against coulomb counting, the Thevenin sag, the top speed KV V and free fall."""

from __future__ import annotations

import math

import numpy as np
import pytest

import tiltri
from helpers import ROOT

G = 9.80665
#: the open-circuit voltage of a LiPo cell at state of charge 0, 0.05, ..., 1 (docs/vehicle.md)
OCV = [3.27, 3.61, 3.69, 3.71, 3.73, 3.75, 3.77, 3.79, 3.80, 3.82, 3.84, 3.85, 3.87, 3.91, 3.95, 3.98, 4.02, 4.08,
       4.11, 4.15, 4.20]


def hover(world: dict, battery: dict | None = None, duration: float = 5.0, airframe: dict | None = None,
          **vehicle) -> tiltri.Scenario:
    """scenarios/vehicle_hover.toml with a [world], a pack, airframe keys and vehicle keys of its own."""
    d = tiltri.load_scenario(ROOT / "scenarios" / "vehicle_hover.toml").model_dump(exclude_none=True)
    d["simulation"]["duration_s"] = duration
    d["world"] = world
    d["vehicle"].update(vehicle)
    d["vehicle"]["airframe"].update(airframe or {})
    if battery is not None:
        d["vehicle"]["battery"] = battery
    return tiltri.parse_scenario(d, "hover.toml")


PACK = {"cells": 6, "capacity_ah": 2.0, "resistance_ohm": 0.03, "initial_soc": 0.9, "avionics_current_a": 0.5}


@pytest.fixture(scope="module")
def flown():
    return tiltri.simulate(hover({"battery": True}, PACK), "rastc_nocuc")


def test_the_state_of_charge_is_coulomb_counting_of_the_pack_current(flown):
    r = flown
    assert r.status == "completed" and r.battery_soc[0] == 0.9
    drawn = np.concatenate([[0.0], np.cumsum(0.5 * (r.battery_current[1:] + r.battery_current[:-1]) * np.diff(r.t))])
    np.testing.assert_allclose(r.battery_soc, 0.9 - drawn / (3600.0 * 2.0), rtol=0, atol=1e-8)
    assert 0.0 < 0.9 - r.battery_soc[-1] < 0.1  # a few percent in 5 s of hover


def test_the_voltage_sags_by_i_r_below_the_open_circuit_curve(flown):
    r = flown
    e = 6 * np.interp(r.battery_soc, np.linspace(0.0, 1.0, 21), OCV)
    np.testing.assert_allclose(r.battery_voltage, e - 0.03 * r.battery_current, rtol=0, atol=1e-9)
    # the current is the motors' plus the avionics', each motor's from its shaft power over its efficiency
    np.testing.assert_allclose(r.battery_current, r.motor_current.sum(axis=1) + 0.5, rtol=1e-12)
    s = tiltri.load_scenario(ROOT / "scenarios" / "vehicle_hover.toml")
    k_m, eta_m = s.vehicle.airframe.k_m_n_m_s2, s.vehicle.airframe.motor_efficiency
    np.testing.assert_allclose(r.motor_current * r.battery_voltage[:, None],
                               k_m * np.abs(r.rotor_speed) ** 3 / eta_m, rtol=1e-12)
    vm = r.vehicle_metrics
    assert vm.voltage_min_v == pytest.approx(r.battery_voltage.min())
    assert vm.energy_wh == pytest.approx(np.trapezoid(r.battery_voltage * r.battery_current, r.t) / 3600.0)


def test_the_rotors_top_speed_follows_the_voltage():
    """A motor of 100 rpm/V on a 6S pack tops out at 100 pi/30 V, well below the hover speed:
    the rotors sit at that limit and the vehicle sinks to the ground."""
    s = hover({"battery": True, "ground": True, "ground_height_m": 5.0}, PACK, duration=5.0,
              airframe={"motor_kv_rpm_v": 100.0})
    r = tiltri.simulate(s, "rastc_nocuc")
    top = 100.0 * math.pi / 30.0 * r.battery_voltage
    late = r.t > 0.3  # twelve of the motors' spin-down time constants after the start at the hover speed
    assert r.rotor_speed[0, 0] > 2 * top[0]
    assert np.max(np.abs(r.rotor_speed[late] - top[late, None])) < 0.05  # held at the limit as the voltage moves
    assert r.status == "crashed" and r.vehicle_metrics.crashed


def test_a_free_fall_from_h_meets_the_ground_at_sqrt_2_g_h():
    faults = [{"time_s": 0.0, "rotor": k, "effectiveness": 0.0} for k in range(3)]
    r = tiltri.simulate(hover({"ground": True, "ground_height_m": 5.0}, faults=faults), "rastc_nocuc")
    assert r.status == "crashed" and r.vehicle_metrics.crashed
    assert r.t_stop == pytest.approx(math.sqrt(2 * 5.0 / G), abs=1.1e-3)  # the step that reaches the plane
    v = r.x_stop[10:13]
    assert np.linalg.norm(v) == pytest.approx(math.sqrt(2 * G * 5.0), rel=2e-3)
    assert r.x_stop[9] >= 5.0 > r.position[-1, 2]  # the contact state is on the plane, the log before it
    assert r.reason.startswith(f"crashed into the ground at {np.linalg.norm(v):.3g} m/s")


def test_a_slow_level_touchdown_is_a_landing():
    """A thrust command that assumes 4 % less mass lets the vehicle settle 0.1 m low: onto a ground
    0.05 m below, slowly and level."""
    s = hover({"ground": True, "ground_height_m": 0.05})
    d = s.model_dump(exclude_none=True)
    d["control"]["model_mass_kg"] = 2.4
    r = tiltri.simulate(tiltri.parse_scenario(d, "sink.toml"), "rastc_nocuc")
    assert r.status == "landed" and not r.vehicle_metrics.crashed
    speed = np.linalg.norm(r.x_stop[10:13])
    assert 0 < speed <= 1.0 and r.reason.startswith(f"landed at {speed:.3g} m/s")
    # the same world without the ground: the vehicle flies on through the plane
    d["world"]["ground"] = False
    assert tiltri.simulate(tiltri.parse_scenario(d, "sink.toml"), "rastc_nocuc").status == "completed"


def test_without_a_battery_the_state_of_charge_is_held_and_nothing_is_logged():
    r = tiltri.simulate(hover({"drag": False}, PACK, duration=0.5), "rastc_nocuc")
    assert np.all(r.battery_soc == 0.9) and np.all(r.battery_voltage == 0.0)
    assert math.isnan(r.vehicle_metrics.energy_wh)
    plain = tiltri.simulate(ROOT / "scenarios" / "vehicle_hover.toml", "rastc_nocuc")
    assert plain.battery_soc is None and plain.x_stop[-1] == 1.0  # the state of charge is a state


@pytest.mark.parametrize("name", ["vehicle_real", "vehicle_hover_severe"])
def test_the_world_scenarios_switch_every_term_on(name):
    s = tiltri.load_scenario(ROOT / "scenarios" / f"{name}.toml")
    w = s.world
    assert w.drag and w.rotor_inertia and w.battery and w.ground and w.wind.turbulence_w20_m_s > 0
    r = tiltri.simulate(s, "rastc_nocuc")
    assert r.status == "completed"
    assert np.std(r.wind, axis=0).min() > 0.1 and r.battery_voltage.min() < r.battery_voltage[0]
