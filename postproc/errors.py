"""The errors that :mod:`postproc` raises for bad input or a failed measurement.

Every one derives from :class:`drumflow_base.errors.DrumflowError`, so that
``python -m postproc`` reports it as one line on stderr and exits with
status 2 without writing anything. Errors about a dump name the file and the
frame (its index in the file and its time step) that caused them.
"""

from drumflow_base.errors import DrumflowError


class PostprocError(DrumflowError):
    """The root of the post-processing errors."""


class DumpFormatError(PostprocError):
    """A dump that cannot be read: truncated, corrupt, or missing a column."""


class GeometryError(PostprocError):
    """The drum geometry is missing, contradictory or out of range."""


class SurfaceNotFoundError(PostprocError):
    """No free surface could be located in a frame."""


class EmptyStripError(PostprocError):
    """The sampling strip, or the deep bed used for the rotation fit, holds no grains."""


class SteadyStateError(PostprocError):
    """Too few frames to choose an averaging window and estimate errors."""


class SettingsError(PostprocError, ValueError):
    """A post-processing setting out of range (also a ValueError, for library callers)."""
