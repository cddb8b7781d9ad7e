"""Monte Carlo robustness campaigns over fault and disturbance envelopes.

A campaign file names a base scenario, the controllers, a sample count, a seed and
a distribution for any scenario parameter: a number, an element of a numeric vector, or a field
of one table of a list of tables (``vehicle.faults[0].effectiveness``). Each sample draws its
parameters from ``numpy.random.default_rng([seed, sample])``, so a sample's values depend on
nothing but the file: not on the number of workers, the chunking or the order of completion.

Loading a campaign checks the file and then draws and validates every sample's scenario,
so that nothing it holds can stop a run half-way.

Work is cut into chunks of consecutive samples; each finished chunk is written as one
Parquet file, atomically, under ``OUT/results/``. Running the same command again skips
the chunks already on disk, so a campaign killed half-way completes with no row lost
and none duplicated. Chunks run on local processes (default; they never outlive the
process that started them) or on a Dask distributed cluster (``scheduler="tcp://HOST:PORT"``).

The file format is documented in docs/campaigns.md.

The package, one module a step: ``config`` (the file's settings and parameters), ``sampling`` (the
plan: every sample drawn and validated), ``loading`` (a file read into a plan), ``engine`` (the
worker processes or the Dask cluster), ``runner`` (chunks run and written, resumed), ``outputs``
(the results read back, the summary) and ``figures`` (its plots, imported only to draw them).
"""

from .config import MIN_TRUNCATED_MASS as MIN_TRUNCATED_MASS
from .config import NAME_PATTERN as NAME_PATTERN
from .config import Campaign as Campaign
from .config import CampaignError as CampaignError
from .config import Finite as Finite
from .config import Parameter as Parameter
from .engine import parallel_map as parallel_map
from .loading import load_campaign as load_campaign
from .loading import load_envelope as load_envelope
from .loading import user_law_files as user_law_files
from .outputs import SUMMARY_COLUMNS as SUMMARY_COLUMNS
from .outputs import controller_order as controller_order
from .outputs import read_results as read_results
from .outputs import summarize as summarize
from .runner import min_effectiveness as min_effectiveness
from .runner import run_campaign as run_campaign
from .runner import run_chunk as run_chunk
from .runner import saved_samples as saved_samples
from .sampling import Plan as Plan
from .sampling import sample_seed as sample_seed

__all__ = ["Campaign", "CampaignError", "load_campaign", "load_envelope", "run_campaign", "read_results",
           "saved_samples", "summarize", "min_effectiveness", "Plan", "Parameter", "Finite", "run_chunk",
           "parallel_map", "sample_seed", "user_law_files", "controller_order", "SUMMARY_COLUMNS", "NAME_PATTERN",
           "MIN_TRUNCATED_MASS"]
