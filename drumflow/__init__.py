"""drumflow: cross-validating DEM rotating-drum flows against the Bonamy-Mills model.

This top-level package owns only what every other package shares: the root
of the error hierarchy, the command-line error contract and atomic file
output. The physics lives in :mod:`dem_cases`, :mod:`postproc` and
:mod:`model`.
"""

from importlib.metadata import PackageNotFoundError, version

from drumflow.errors import DrumflowError

try:
    __version__ = version("drumflow")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0+unknown"

__all__ = ["DrumflowError", "__version__"]
