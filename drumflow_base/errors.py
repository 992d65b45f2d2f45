"""The root of drumflow's error hierarchy.

Each package derives its own errors from :class:`DrumflowError`
(``SceneError`` in :mod:`dem_cases`, ``DumpFormatError`` in :mod:`postproc`,
``FitError`` in :mod:`model`), so that a command line can tell the user's
mistakes, which it reports in one line, from bugs, which keep their traceback.
"""


class DrumflowError(Exception):
    """Bad input or a failed computation that the user can act on."""
