"""``python -m postproc``: see :mod:`postproc.cli`."""

import sys

from postproc.cli import cli

sys.exit(cli())
