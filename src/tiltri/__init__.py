"""tiltri: fault-tolerant attitude control of tilt tri-rotor UAVs.

Reproduces and extends the NN-based robust adaptive super-twisting sliding
mode fault-tolerant controller (RASTC) of Chao, Bai, Wang and Yin,
The Aeronautical Journal (2024), on a C99 core.
"""

from .controllers import CORE_CONTROLLERS as CORE_CONTROLLERS
from .controllers import PAPER_CONTROLLERS as PAPER_CONTROLLERS
from .controllers import Controller as Controller
from .controllers import ControlOutput as ControlOutput
from .controllers import ControllerError as ControllerError
from .controllers import Measurement as Measurement
from .controllers import NativeLaw as NativeLaw
from .controllers import Reference as Reference
from .controllers import load_controller as load_controller
from .metrics import Metrics as Metrics
from .metrics import VehicleMetrics as VehicleMetrics
from .metrics import compute_metrics as compute_metrics
from .metrics import vehicle_metrics as vehicle_metrics
from .scenario import Scenario as Scenario
from .scenario import ScenarioError as ScenarioError
from .scenario import ScenarioWarning as ScenarioWarning
from .scenario import load_scenario as load_scenario
from .scenario import parse_scenario as parse_scenario
from .simulate import STATE_NAMES as STATE_NAMES
from .simulate import Result as Result
from .simulate import run_metrics as run_metrics
from .simulate import run_metrics_batch as run_metrics_batch
from .simulate import run_metrics_many as run_metrics_many
from .simulate import simulate as simulate
from ._version import __version__ as __version__

