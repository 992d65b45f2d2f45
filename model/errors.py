"""Errors raised by :mod:`model`.

All of them derive from :class:`drumflow_base.errors.DrumflowError`, so the command
line reports them in one line and exits with status 2. An invalid parameter or
data value is also a :class:`ValueError`, which is what callers of the equation
functions expect.
"""

from drumflow_base.errors import DrumflowError


class ModelError(DrumflowError):
    """Root of the errors raised by the model package."""


class ParameterError(ModelError, ValueError):
    """A parameter or data value outside the domain of the equations.

    The message names the argument, the value received and what is allowed.
    """


class FitError(ModelError):
    """A fit that cannot be carried out (too few points, no usable start)."""


class UsageError(ModelError):
    """A command line that does not parse (unknown flag, missing argument)."""
