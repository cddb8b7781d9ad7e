"""[control]: the outer gains every law shares, the paper's blocks, and the block of each law
beyond the paper, built from its params table."""

from __future__ import annotations

from typing import Annotated

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, create_model

from .. import _core
from ._types import Positive, Real, _as_tuple, _capacity, _Model, _vec3, table_fields, table_model


#: [control.super_twisting]: the adaptive super-twisting gains of RASTC, (25)-(26)
SuperTwisting = table_model("SuperTwisting", "control.super_twisting", "RASTC's super-twisting term (tt_rastc_params).")
#: [control.rbf]: the RBF network of RASTC, (22)-(23), (27): its centres set n_nodes and mu
RBF = table_model("RBF", "control.rbf", "RASTC's RBF network (tt_rastc_params).", first={
    "centers": (Annotated[tuple[Real, ...], BeforeValidator(_as_tuple), Field(min_length=1),
                          _capacity("TT_RBF_MAX_NODES", "centres")], ...)}, initial_weight=(Real, 0.0))
#: [control.dynamic_signal]: the dynamic signal r of (16)
DynamicSignal = table_model("DynamicSignal", "control.dynamic_signal", "RASTC's dynamic signal (tt_rastc_params).")
#: [control.smc]: the paper's traditional SMC
SMC = table_model("SMC", "control.smc", "The switching gain of the paper's SMC (tt_smc_params).")


class _LawBlock(_Model):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, populate_by_name=True)


def law_block(law: str) -> type[BaseModel] | None:
    """The ``[control.LAW]`` block of a law beyond the paper, built from its params table: each
    member keyed ``control.LAW.KEY`` is a key with the member's range, unit and default."""
    info = _core.LAW_INFO[law]
    if info.paper or not table_fields(f"control.{law}"):
        return None
    return table_model(f"Control_{law}", f"control.{law}", f"[control.{law}]: {info.summary} ({info.params_type}).",
                       _LawBlock)


#: the blocks of the laws beyond the paper, by law, in the registry's order
LAW_BLOCKS: dict[str, type[BaseModel]] = {law: m for law in _core.LAWS if (m := law_block(law)) is not None}


_OUTER_KEYS = table_fields("control", skip=("model_inertia_kg_m2", "model_mass_kg", "torque_limit_n_m",
                                           "anti_windup"))  # the outer gains k0, k1, k2, (13) and (24)


class _PaperControl(_Model):
    integral_gain_1_s2: _OUTER_KEYS["integral_gain_1_s2"][0]  # type: ignore[valid-type]
    attitude_gain_1_s: _OUTER_KEYS["attitude_gain_1_s"][0]  # type: ignore[valid-type]
    rate_gain_1_s: _OUTER_KEYS["rate_gain_1_s"][0]  # type: ignore[valid-type]
    model_inertia_kg_m2: _vec3(Positive) | None = None
    model_mass_kg: Positive | None = None  # mass the thrust command assumes; defaults to vehicle.mass_kg
    torque_limit_n_m: _vec3(Positive) | None = None  # per-axis |u_i| limit; none by default (the paper)
    anti_windup: bool = True  # with a limit: hold states that would push a saturated axis further
    super_twisting: SuperTwisting
    rbf: RBF
    dynamic_signal: DynamicSignal
    smc: SMC


#: [control]: the outer gains and limits every law shares, the paper's blocks, and one block per law
#: beyond the paper (LAW_BLOCKS), each with its table's defaults
Control = create_model("Control", __base__=_PaperControl, __module__=__name__,
                       **{law: (model, model()) for law, model in LAW_BLOCKS.items()})
