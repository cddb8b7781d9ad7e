"""``tiltri report``: one self-contained HTML page from the outputs of the studies (``paper``,
``cases``, ``vehicle``, ``sensing``), of campaigns, and of any folder of ``*.csv`` tables.

The page holds every table, interactive figures (plotly: zoom, pan, values on hover) drawn from
the series the studies wrote, the values of every scenario flown, tiltri's version, and the
SHA-256 of every input file. plotly.js is inlined once, every style is inline, and no element
refers to anything outside the file: it opens with no network.

Data flows one way: the report reads what the studies wrote (``manifest.json``, the tables,
``series/*.parquet``) and never runs a simulation. Long series are decimated for drawing, to at
most :data:`MAX_POINTS` points per curve, keeping the smallest and largest value of each span so
that peaks and chattering keep their extent; the page says so under every figure it applies to.
See docs/report.md.

The package: ``reading`` (which folders hold what, in the studies' order, every file read
noted), ``figures`` (the interactive figures, from the series and results), ``columns`` (what
each table column means, its unit, and why a cell of it can be NaN) and ``page`` (the sections,
the tables with their legends, and the HTML file).
"""

from .figures import AXES as AXES
from .figures import LAW_COLOURS as LAW_COLOURS
from .figures import MAX_POINTS as MAX_POINTS
from .figures import SERIES_COLOURS as SERIES_COLOURS
from .figures import STUDY_FIGURES as STUDY_FIGURES
from .figures import decimate as decimate
from .page import IMAGE_LIMIT as IMAGE_LIMIT
from .page import JSON_LIMIT as JSON_LIMIT
from .page import STUDY_TITLES as STUDY_TITLES
from .page import Report as Report
from .page import build_report as build_report
from .reading import ReportError as ReportError
from .reading import find_outputs as find_outputs

__all__ = ["ReportError", "build_report", "find_outputs", "decimate", "MAX_POINTS", "Report", "IMAGE_LIMIT",
           "JSON_LIMIT", "STUDY_TITLES", "LAW_COLOURS", "SERIES_COLOURS", "AXES", "STUDY_FIGURES"]
