"""``python -m model``: fit profiles (``fit``) or redraw the paper's Fig. 2 (``paper-figure``)."""

import sys

from drumflow_base.cli import run_cli
from model.cli import main

if __name__ == "__main__":
    sys.exit(run_cli(main))
