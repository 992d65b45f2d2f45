"""The profile table that :mod:`postproc` writes and :mod:`model` reads.

The one place the two packages agree on: the leading columns of a depth
profile CSV, in their order. Depth ``z`` is in grain diameters (0 at the free
surface, negative into the bed), velocities in sqrt(g d), temperature in g d.
"""

PROFILE_COLUMNS = (
    "z",
    "velocity",
    "velocity_err",
    "volume_fraction",
    "volume_fraction_err",
    "temperature",
    "n_samples",
    "velocity_rel",
    "velocity_rel_err",
)
"""Leading columns of a profile CSV; more may follow them."""
