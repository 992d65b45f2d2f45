"""Errors raised by :mod:`dem_cases`."""

from drumflow_base.errors import DrumflowError


class SceneError(DrumflowError):
    """A scene file that cannot be read or does not validate."""


class RenderError(DrumflowError):
    """A run folder that cannot be written or read back."""


class RunError(DrumflowError):
    """A LIGGGHTS run that failed, was refused or cannot be resumed."""
