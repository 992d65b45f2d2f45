"""drumflow's ground layer: what every other package of the project shares.

It imports nothing of the project. It owns the root of the error hierarchy
(:mod:`drumflow_base.errors`), atomic file output (:mod:`drumflow_base.io`),
the one-line command-line contract (:mod:`drumflow_base.cli`), the profile
table that :mod:`postproc` writes and :mod:`model` reads
(:mod:`drumflow_base.profile_table`), the reader of a run folder's
``scene.json`` and ``diagnostics.json`` (:mod:`drumflow_base.run_record`),
and the statistics every fit and verdict uses (:mod:`drumflow_base.stats`).
"""

from importlib.metadata import PackageNotFoundError, version

from drumflow_base.errors import DrumflowError

try:
    __version__ = version("drumflow")
except PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0+unknown"

__all__ = ["DrumflowError", "__version__"]
