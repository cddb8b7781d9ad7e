"""The version of tiltri, in a module of its own so that the modules that record it (manifests,
reports, exported runs) need not import the package's __init__."""

__version__ = "0.1.0"
