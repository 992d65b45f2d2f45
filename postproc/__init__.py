"""postproc: coarse-grained depth profiles from rotating-drum dumps.

This package turns LIGGGHTS or LAMMPS dumps of a rotating drum into the
profiles that the Bonamy-Mills model is fitted to: the velocity v_x(z), the
volume fraction nu(z) and the granular temperature T(z) along the normal to
the free surface at the drum centre (Fig. 1b of the paper), with the
surface angle theta, the measured rotation rate of the bed, an automatically
chosen steady-state window and block-averaged standard errors.

Modules: :mod:`~postproc.dumps` (readers), :mod:`~postproc.geometry` (drum,
free surface, bed rotation), :mod:`~postproc.kernels`,
:mod:`~postproc.profiles` (:class:`DepthProfile`), :mod:`~postproc.steady`
(MSER window, block averaging), :mod:`~postproc.snapshot`,
:mod:`~postproc.synthetic` (dumps with known profiles) and
:mod:`~postproc.cli` (``python -m postproc``).

Inside the package everything is dimensionless: lengths in grain diameters
d, times in sqrt(d/g), velocities in sqrt(g d), rotation rates in
sqrt(g/d), temperature in g d. SI appears only where dumps are read, in names
ending in ``_si``.
"""

from postproc.dumps import DumpFrame, read_dumps, scan_dumps
from postproc.errors import (
    DumpFormatError,
    EmptyStripError,
    GeometryError,
    PostprocError,
    SettingsError,
    SteadyStateError,
    SurfaceNotFoundError,
)
from postproc.geometry import DrumGeometry, FreeSurface, find_free_surface, fit_bed_rotation
from postproc.kernels import make_kernel
from postproc.profiles import PROFILE_COLUMNS, DepthProfile, ProfileSettings, coarse_grain, coarse_grain_dumps
from postproc.steady import SteadyWindow, block_mean, block_ratio, find_steady_window, mser_truncation

__all__ = [
    "PROFILE_COLUMNS",
    "DepthProfile",
    "DrumGeometry",
    "DumpFormatError",
    "DumpFrame",
    "EmptyStripError",
    "FreeSurface",
    "GeometryError",
    "PostprocError",
    "ProfileSettings",
    "SettingsError",
    "SteadyStateError",
    "SteadyWindow",
    "SurfaceNotFoundError",
    "block_mean",
    "block_ratio",
    "coarse_grain",
    "coarse_grain_dumps",
    "find_free_surface",
    "find_steady_window",
    "fit_bed_rotation",
    "make_kernel",
    "mser_truncation",
    "read_dumps",
    "scan_dumps",
]
