"""drumflow: cross-validating DEM rotating-drum flows against the Bonamy-Mills model.

This package is the top of the project: the campaign (:mod:`drumflow.campaign`)
and the report (:mod:`drumflow.report`). The physics lives in
:mod:`dem_cases`, :mod:`postproc` and :mod:`model`, on the ground layer
:mod:`drumflow_base`. :mod:`drumflow.kill_anywhere` SIGKILLs the workflow
inside a chosen rule and checks what it left, for its test and its benchmark.
"""

from drumflow_base import __version__

__all__ = ["__version__"]
