"""Reading a campaign file into a :class:`~tiltri.campaign.sampling.Plan`: the file and its base
scenario checked, the user laws it names loaded once, and the digest that a results folder is
resumed by."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from ..controllers import CORE_CONTROLLERS, ControllerError, load_controller, spec_file
from ..scenario import Scenario, ScenarioError, parse_scenario, read_toml, validate
from .config import _SAMPLER, Campaign, CampaignError
from .sampling import Plan

__all__ = ["load_campaign", "load_envelope", "user_law_files"]


def _base_data(scenario: Scenario) -> dict:
    """A base scenario as the data a campaign draws into."""
    base = scenario.model_dump(mode="python")
    # the laws keep the base scenario's model inertia when the vehicle's inertia is sampled
    base["control"]["model_inertia_kg_m2"] = list(scenario.model_inertia)
    return base


def load_envelope(path: str | Path, base: Scenario | None = None) -> Plan:
    """The envelope of a campaign file, for drawing scenarios one at a time (:meth:`Plan.draw`,
    the per-episode sampling of ``tiltri.gym``): its ``[[parameter]]`` entries over ``base``
    (default: the file's own base scenario). The file is checked as :func:`load_campaign` checks
    it, against that base; its sample count, controllers and seed are not used."""
    plan = load_campaign(path, samples=1)
    if base is None:
        return plan
    data = _base_data(base)
    return Plan(plan.campaign, data, plan.source, hashlib.sha256(json.dumps(
        [plan.campaign.model_dump(mode="json"), data, _SAMPLER], sort_keys=True, default=str).encode()).hexdigest())


def load_campaign(path: str | Path, samples: int | None = None, seed: int | None = None) -> Plan:
    """Read and validate a campaign file (and its base scenario) before any run.

    ``samples`` and ``seed`` override the file's count and seed. Raises :class:`CampaignError`.
    """
    path = Path(path)
    source = str(path)
    try:
        raw = read_toml(path)
    except ScenarioError as err:
        raise CampaignError(err.source, err.field, err.value, err.allowed) from None
    if samples is not None:
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise CampaignError(source, "--samples", samples, "must be a positive integer")
        raw["samples"] = samples
    if seed is not None:
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise CampaignError(source, "seed", seed, "must be an integer >= 0")
        raw["seed"] = seed
    campaign = validate(Campaign, raw, source, CampaignError)
    base_path = (path.parent / campaign.base).resolve()
    try:
        base_scenario = parse_scenario(read_toml(base_path), str(base_path))
    except ScenarioError as err:
        raise CampaignError(source, "base", campaign.base, f"is not a valid scenario: {err}") from None
    base = _base_data(base_scenario)
    laws = _user_law_files(campaign, base_scenario, source, path.resolve().parent)
    what = [campaign.model_dump(mode="json"), base, _SAMPLER] + ([laws] if laws else [])  # core laws only: as before
    digest = hashlib.sha256(json.dumps(what, sort_keys=True, default=str).encode()).hexdigest()
    return Plan(campaign, base, source, digest)


def _user_law_files(campaign: Campaign, scenario: Scenario, source: str, folder: Path) -> dict[str, str]:
    return user_law_files(campaign.controllers, scenario, source, folder, "controllers", CampaignError)


def user_law_files(names, scenario: Scenario, source: str, folder: Path, field: str,
                   error: type[CampaignError] = CampaignError) -> dict[str, str]:
    """Load every user law of ``names`` once, on ``scenario``, so that a spec that does not resolve
    stops a campaign or a contest before its first run (``error`` naming ``field[k]``); returns the
    SHA-256 of each law's file (results are resumed only with the same code)."""
    digests = {}
    for k, name in enumerate(names):
        if name in CORE_CONTROLLERS:
            continue
        try:
            load_controller(name, scenario, base=folder)
            file = spec_file(name, folder)
        except ControllerError as err:
            raise error(source, f"{field}[{k}]", name, err.allowed) from None
        digests[name] = hashlib.sha256(file.read_bytes()).hexdigest() if file is not None and file.is_file() else ""
    return digests
