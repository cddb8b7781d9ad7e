"""Scenario files: one TOML loader that turns a file into frozen, validated objects.

Angles in a file may be given in degrees where the key says so (``_deg``,
``_deg_s``); everything the simulation sees is SI (rad, rad/s, N m, s).
Unknown keys, wrong types and out-of-range values are errors that name the
file, the field, the value and the allowed range (:class:`ScenarioError`).
Each section whose keys set members of the core's structs one for one is built
from the core's parameter tables (tt_params.h): its ranges, units and defaults.

The modules: ``_types`` (value types, table-built keys), ``_world`` (vehicle,
airframe, faults, disturbance), ``_sensing`` (sensors, estimator), ``_control``
(the laws' blocks), ``_model`` (the scenario), ``_checks`` (checks across
sections), ``_load`` (files, ``extends``, presets). The layout is documented
field by field in ``scenarios/paper.toml`` and in ``docs/scenarios.md``.
"""

from .._core import scenario_field_of as scenario_field_of
from ..errors import ScenarioError as ScenarioError
from ..errors import ScenarioWarning as ScenarioWarning
from ..errors import _show as _show
from ..errors import _warn as _warn
from ._checks import RunLimits as RunLimits
from ._checks import check_precision as check_precision
from ._checks import run_limits as run_limits
from ._control import LAW_BLOCKS as LAW_BLOCKS
from ._control import RBF as RBF
from ._control import SMC as SMC
from ._control import Control as Control
from ._control import DynamicSignal as DynamicSignal
from ._control import SuperTwisting as SuperTwisting
from ._control import law_block as law_block
from ._load import airframe_presets as airframe_presets
from ._load import load_scenario as load_scenario
from ._load import merge as merge
from ._load import parse_scenario as parse_scenario
from ._load import read_toml as read_toml
from ._load import recording_reads as recording_reads
from ._load import sensor_presets as sensor_presets
from ._load import validate as validate
from ._model import Command as Command
from ._model import Scenario as Scenario
from ._model import Simulation as Simulation
from ._sensing import AccelSensor as AccelSensor
from ._sensing import Estimator as Estimator
from ._sensing import GyroSensor as GyroSensor
from ._sensing import HeadingSensor as HeadingSensor
from ._sensing import Sensors as Sensors
from ._types import Attitude as Attitude
from ._types import NonNegative as NonNegative
from ._types import Positive as Positive
from ._types import Real as Real
from ._types import _as_tuple as _as_tuple
from ._types import _Interval as _Interval
from ._types import _Model as _Model
from ._types import _real as _real
from ._types import _vec3 as _vec3
from ._types import table_fields as table_fields
from ._types import table_model as table_model
from ._world import ActuatorFault as ActuatorFault
from ._world import Actuators as Actuators
from ._world import Airframe as Airframe
from ._world import AltitudeHold as AltitudeHold
from ._world import Disturbance as Disturbance
from ._world import FaultEvent as FaultEvent
from ._world import Rotor as Rotor
from ._world import UnmodeledDynamics as UnmodeledDynamics
from ._world import Uncertainty as Uncertainty
from ._world import Vehicle as Vehicle
from ._world import VehicleFault as VehicleFault

__all__ = ["Scenario", "ScenarioError", "ScenarioWarning", "RunLimits", "run_limits", "check_precision",
           "load_scenario", "parse_scenario", "recording_reads"]
