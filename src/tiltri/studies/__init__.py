"""The studies: each runs its scenarios and writes its table and figures, one module a study.

* :mod:`~tiltri.studies.paper`: the paper's simulation study (Section 4), Table 1 and Figs 3-9;
* :mod:`~tiltri.studies.cases`: the robustness cases, Table 2 and Figs 10-13;
* :mod:`~tiltri.studies.vehicle`: the paper's study on the rotor-level vehicle, Table 3 and Figs 14-20;
* :mod:`~tiltri.studies.sensing`: the laws with simulated sensors and the attitude estimator in the
  loop, Table 4 and Figs 21-22.

Data flows one way: scenario -> runs -> metrics table and figures. Beside its table and figures
each study writes what a report needs without running anything again (``tiltri report``,
docs/report.md): ``series/*.parquet``, every logged signal of every run, and ``manifest.json``
(``_common``). The figures share their styles and helpers (``_style``).
"""

from ._common import MANIFEST_FORMAT as MANIFEST_FORMAT
from ._common import RESPONSE_COLUMNS as RESPONSE_COLUMNS
from ._common import TABLE_COLUMNS as TABLE_COLUMNS
from ._common import bundled_scenario as bundled_scenario
from ._common import metrics_table_csv as metrics_table_csv
from ._common import metrics_table_md as metrics_table_md
from ._common import sha256_file as sha256_file
from ._common import write_manifest as write_manifest
from .cases import CASES as CASES
from .cases import CASES_COLUMNS as CASES_COLUMNS
from .cases import CASES_RESPONSE_COLUMNS as CASES_RESPONSE_COLUMNS
from .cases import run_cases as run_cases
from .paper import run_paper as run_paper
from .sensing import SENSING_AIRFRAME as SENSING_AIRFRAME
from .sensing import SENSING_COLUMNS as SENSING_COLUMNS
from .sensing import SENSING_CONDITIONS as SENSING_CONDITIONS
from .sensing import SENSING_PLANTS as SENSING_PLANTS
from .sensing import SENSING_SEED as SENSING_SEED
from .sensing import run_sensing as run_sensing
from .sensing import sensing_row as sensing_row
from .sensing import sensing_title as sensing_title
from .sensing import sensing_variant as sensing_variant
from .vehicle import VEHICLE_AIRFRAMES as VEHICLE_AIRFRAMES
from .vehicle import VEHICLE_COLUMNS as VEHICLE_COLUMNS
from .vehicle import VEHICLE_CONDITIONS as VEHICLE_CONDITIONS
from .vehicle import VEHICLE_ONSET_S as VEHICLE_ONSET_S
from .vehicle import VEHICLE_SERVO as VEHICLE_SERVO
from .vehicle import run_vehicle as run_vehicle
from .vehicle import vehicle_condition_title as vehicle_condition_title
from .vehicle import vehicle_row as vehicle_row
from .vehicle import vehicle_variant as vehicle_variant

__all__ = ["bundled_scenario", "run_paper", "run_cases", "run_vehicle", "vehicle_variant", "vehicle_row",
           "vehicle_condition_title", "metrics_table_csv", "RESPONSE_COLUMNS", "CASES_RESPONSE_COLUMNS",
           "metrics_table_md", "VEHICLE_AIRFRAMES", "VEHICLE_CONDITIONS", "VEHICLE_COLUMNS", "VEHICLE_ONSET_S",
           "VEHICLE_SERVO", "run_sensing", "sensing_variant", "sensing_row", "sensing_title", "SENSING_PLANTS",
           "SENSING_CONDITIONS", "SENSING_COLUMNS", "SENSING_SEED", "SENSING_AIRFRAME", "write_manifest", "sha256_file",
           "MANIFEST_FORMAT", "TABLE_COLUMNS", "CASES", "CASES_COLUMNS"]
