"""Thin ctypes binding over the C core (``core/``).

The binding builds the core's structs from its tables, fills them from a validated
:class:`~tiltri.scenario.Scenario`, allocates the output arrays and calls
``tt_sim_run``. All of the math is in C. What the core defines is read from it,
never re-typed here: the status codes and their meanings (``tt_status_name``,
``tt_status_str``), the laws (``tt_law``), the capacity limits (``tt_limit``) and
the names of the plant states (``tt_plant``), and every struct: its structure is built from the
table the core exports (``tt_struct``, tt_params.h) and checked against the library's offsets
and sizes, member by member, at load.

The package: ``_tables`` (the struct tables and the structures built from them),
``_registry`` (status codes, laws, limits, plants, read at import), ``_binding`` (the
loaded library, the structs a scenario fills, the run).
"""

from ._batch import BATCH_LAWS as BATCH_LAWS
from ._batch import report_of as report_of
from ._batch import run_batch as run_batch
from ._batch_vehicle import run_vehicle_batch as run_vehicle_batch
from ._binding import Core as Core
from ._binding import default_of as default_of
from ._binding import LOG_ITEM_BYTES as LOG_ITEM_BYTES
from ._binding import LOG_SCALARS as LOG_SCALARS
from ._binding import LOG_VECTORS as LOG_VECTORS
from ._binding import VEHICLE_LOG as VEHICLE_LOG
from ._binding import fill_keyed as fill_keyed
from ._binding import load as load
from ._binding import log_columns as log_columns
from ._binding import plant_params as plant_params
from ._binding import run as run
from ._binding import scenario_value as scenario_value
from ._binding import sim_params as sim_params
from ._binding import vehicle_params as vehicle_params
from ._registry import ALLOC_MAX_ROTORS as ALLOC_MAX_ROTORS
from ._registry import Actuation as Actuation
from ._registry import CMD_MAX_STEPS as CMD_MAX_STEPS
from ._registry import Command as Command
from ._registry import DIVERGED as DIVERGED
from ._registry import GROUNDED as GROUNDED
from ._registry import ENV_INPUT as ENV_INPUT
from ._registry import ENV_TORQUE as ENV_TORQUE
from ._registry import EnvParams as EnvParams
from ._registry import EnvState as EnvState
from ._registry import FAULT_MAX_EVENTS as FAULT_MAX_EVENTS
from ._registry import GRAVITY as GRAVITY
from ._registry import LAWS as LAWS
from ._registry import LAW_INFO as LAW_INFO
from ._registry import LIMITS as LIMITS
from ._registry import LOG_FIELDS as LOG_FIELDS
from ._registry import LawEntry as LawEntry
from ._registry import Limit as Limit
from ._registry import Log as Log
from ._registry import PAPER_LAWS as PAPER_LAWS
from ._registry import PLANTS as PLANTS
from ._registry import PLANT_NX as PLANT_NX
from ._registry import PLANT_STATES as PLANT_STATES
from ._registry import PLANT_UNITS as PLANT_UNITS
from ._registry import PlantModel as PlantModel
from ._registry import PlantParams as PlantParams
from ._registry import RBF_MAX_NODES as RBF_MAX_NODES
from ._registry import Report as Report
from ._registry import SIM_NU_MAX as SIM_NU_MAX
from ._registry import SIM_NX_MAX as SIM_NX_MAX
from ._registry import STATUS as STATUS
from ._registry import Sensing as Sensing
from ._registry import SimParams as SimParams
from ._registry import SimPlant as SimPlant
from ._registry import Status as Status
from ._registry import TABLES as TABLES
from ._registry import Truth as Truth
from ._registry import Types as Types
from ._registry import VEHICLE_MAX_FAULTS as VEHICLE_MAX_FAULTS
from ._registry import VEHICLE_MAX_ROTORS as VEHICLE_MAX_ROTORS
from ._registry import VehicleParams as VehicleParams
from ._registry import _CODES as _CODES
from ._registry import _DERIVED_FIELDS as _DERIVED_FIELDS
from ._registry import _KEYS as _KEYS
from ._registry import _STRUCTS as _STRUCTS
from ._registry import _declare_registry as _declare_registry
from ._registry import _read_registry as _read_registry
from ._registry import member_of_key as member_of_key
from ._registry import scenario_field_of as scenario_field_of
from ._tables import CLOSED as CLOSED
from ._tables import HI_OPEN as HI_OPEN
from ._tables import LO_OPEN as LO_OPEN
from ._tables import Member as Member
from ._tables import MemberInfo as MemberInfo
from ._tables import OPEN as OPEN
from ._tables import StructInfo as StructInfo
from ._tables import TABLE_INF as TABLE_INF
from ._tables import Table as Table
from ._tables import _LIBS as _LIBS
from ._tables import _SCALARS as _SCALARS
from ._tables import _arr as _arr
from ._tables import _dp as _dp
from ._tables import _lib_path as _lib_path
from ._tables import _read_tables as _read_tables
from ._tables import _uses_real as _uses_real
from ._tables import build_structs as build_structs
from ._tables import class_name as class_name
from ._tables import Interval as Interval
