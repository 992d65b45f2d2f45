"""Input checks shared by the equation and fitting functions.

Every check raises :class:`model.errors.ParameterError` (a ``ValueError``)
whose message names the argument, the value received and what is allowed.
"""

import math
import numbers

import numpy as np

from model.errors import ParameterError

FORMS = ("asymptotic", "full")


def check_scalar(name, value, *, gt=None, ge=None, le=None, lt=None, unit=""):
    """Return `value` as a float after checking it is a finite real in range."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real | np.floating | np.integer):
        msg = f"{name}={value!r} must be a real number"
        raise ParameterError(msg)
    x = float(value)
    suffix = f" ({unit})" if unit else ""
    if not math.isfinite(x):
        msg = f"{name}={value!r} must be finite{suffix}"
        raise ParameterError(msg)
    if gt is not None and not x > gt:
        msg = f"{name}={value!r} must be > {gt}{suffix}"
        raise ParameterError(msg)
    if ge is not None and not x >= ge:
        msg = f"{name}={value!r} must be >= {ge}{suffix}"
        raise ParameterError(msg)
    if lt is not None and not x < lt:
        msg = f"{name}={value!r} must be < {lt}{suffix}"
        raise ParameterError(msg)
    if le is not None and not x <= le:
        msg = f"{name}={value!r} must be <= {le}{suffix}"
        raise ParameterError(msg)
    return x


def check_array(name, value, *, ndim=None):
    """Return `value` as a float64 array after checking every entry is finite."""
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        msg = f"{name} must be an array of real numbers, got {type(value).__name__}"
        raise ParameterError(msg) from None
    if ndim is not None and arr.ndim != ndim:
        msg = f"{name} must be {ndim}-dimensional, got shape {arr.shape}"
        raise ParameterError(msg)
    bad = ~np.isfinite(arr)
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        where = index[0] if len(index) == 1 else index
        msg = f"{name} contains {float(arr[index])!r} at index {where}; all values must be finite"
        raise ParameterError(msg)
    return arr


def check_depth(z, *, H=None):
    """Return depths as float64 after checking z <= 0 and, with H, z >= -H."""
    z = check_array("z", z)
    if z.size and z.max() > 0.0:
        msg = f"z contains {float(z.max())!r} > 0; depth is <= 0 below the free surface (grain diameters)"
        raise ParameterError(msg)
    if H is not None and z.size and z.min() < -H:
        msg = f"z contains {float(z.min())!r} < -H={-H!r}; the drum ends at z = -H"
        raise ParameterError(msg)
    return z


def check_form(form):
    """Check `form` is one of :data:`FORMS`."""
    if form not in FORMS:
        msg = f"form={form!r} must be one of {', '.join(repr(f) for f in FORMS)}"
        raise ParameterError(msg)
    return form


def check_drum(omega, H, R=None):
    """Check the drum parameters; return (omega, H) with H a float or None.

    H is required when omega > 0 and must exceed R whenever both are given.
    """
    omega = check_scalar("omega", omega, ge=0.0, unit="sqrt(g/d)")
    if H is None:
        if omega > 0.0:
            msg = f"H is required when omega={omega!r} > 0 (Eq. 16 needs the drum radius)"
            raise ParameterError(msg)
        return omega, None
    H = check_scalar("H", H, gt=0.0, unit="grain diameters")
    if R is not None and not H > R:
        msg = f"H={H!r} must be > R={R!r}: the flowing layer must fit inside the drum"
        raise ParameterError(msg)
    return omega, H
