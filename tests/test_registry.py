"""The Python side mirrors the core's registry (docs/extending.md): every law and plant the core
names has its mirror, its filler and its scenario block, and every list of names is the core's."""

from __future__ import annotations

import ctypes as C

import pytest

import tiltri
from tiltri import _core, cli
from tiltri.campaign import Campaign
from tiltri.scenario import Control, airframe_presets

CORE = _core.load()
LIB = CORE.lib


def _laws():
    return [LIB.tt_law(i).contents for i in range(LIB.tt_law_count())]


def test_law_names_everywhere_are_the_registry_s():
    names = tuple(info.name.decode() for info in _laws())
    assert tiltri.CORE_CONTROLLERS == names == tuple(CORE.laws)
    run = next(a for a in cli.build_parser()._subparsers._group_actions[0].choices["run"]._actions
               if a.dest == "controller")
    assert run.choices is None  # user laws too: the names are checked when the run loads the law
    assert f"({', '.join(names)}; default rastc)" in run.help
    assert Campaign.model_fields["controllers"].default == tiltri.PAPER_CONTROLLERS == names[:3]


@pytest.mark.parametrize("precision", ["float64", "float32"])
def test_every_law_has_a_mirror_and_a_filler_of_its_structs(precision, paper):
    core = _core.load(precision)
    for i in range(core.lib.tt_law_count()):
        info = core.lib.tt_law(i).contents
        ptype, stype = info.params_type.decode(), info.state_type.decode()
        assert C.sizeof(core.T.by_c_name[ptype]) == info.params_size
        if stype in core.T.by_c_name:  # a state Python never reads may stay opaque (sized by the registry)
            assert C.sizeof(core.T.by_c_name[stype]) == info.state_size
        assert ptype in core._fillers
        ctrl, _ = core.setup_law(info.name.decode(), paper)  # the filler's struct passes the core's check
        assert ctrl.step and ctrl.state


def test_every_law_params_type_has_a_scenario_block():
    blocks = {"tt_rastc_params": ("super_twisting", "rbf", "dynamic_signal"), "tt_smc_params": ("smc",),
              "tt_pid_params": ("pid",), "tt_stsmc_params": ("stsmc",), "tt_astsmc_params": ("astsmc",),
              "tt_indi_params": ("indi",), "tt_geometric_params": ("geometric",)}
    for info in _laws():
        for block in blocks[info.params_type.decode()]:
            assert block in Control.model_fields


def test_every_plant_is_mirrored_and_filled():
    fill = {"tt_plant_params": _core.plant_params, "tt_vehicle_params": _core.vehicle_params}
    mirrors = {"tt_plant_params": _core.PlantParams, "tt_vehicle_params": _core.VehicleParams}
    for i in range(LIB.tt_plant_count()):
        info = LIB.tt_plant(i).contents
        name, ptype = info.name.decode(), info.params_type.decode()
        assert ptype in fill and C.sizeof(mirrors[ptype]) == LIB.tt_abi_sizeof(ptype.encode())
        model = CORE.plants[name]
        assert model.nx == info.nx == len(_core.PLANTS[name][0]) <= _core.SIM_NX_MAX
        assert _core.PLANTS[name][0][:7] == _core.PLANT_STATES  # every plant starts with the attitude block
    assert set(CORE.plants) == {"attitude", "vehicle"}


def test_every_airframe_preset_loads_and_passes_the_flight_software_check(paper):
    d = paper.model_dump()
    d["actuator_fault"] = {"effectiveness": [1.0, 1.0, 1.0], "bias_torque_n_m": [0.0, 0.0, 0.0], "events": []}
    for name in airframe_presets():
        d["vehicle"]["airframe"] = name
        s = tiltri.parse_scenario({k: v for k, v in d.items() if v is not None}, name)
        assert s.plant == "vehicle" and CORE.setup_actuation(s) is not None
