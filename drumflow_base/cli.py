"""The command-line contract shared by ``python -m dem_cases``, ``postproc`` and ``model``.

A project error is printed as one line on stderr and the process exits with
status 2; nothing else is printed and nothing is written. Anything else is a
bug and keeps its traceback.
"""

import argparse
import sys
from collections.abc import Callable, Sequence

from drumflow_base.errors import DrumflowError

EXIT_USAGE = 2


def run_cli(main: Callable[[Sequence[str] | None], int | None], argv: Sequence[str] | None = None) -> int:
    """Call ``main(argv)``, turning a :class:`DrumflowError` into one line and exit 2.

    Parameters
    ----------
    main : callable
        The command's entry point. It returns an exit status or ``None`` (0).
    argv : sequence of str, optional
        Arguments without the program name; ``None`` reads ``sys.argv``.

    Returns
    -------
    int
        The exit status.
    """
    try:
        status = main(argv)
    except DrumflowError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    return 0 if status is None else int(status)


class ArgumentParser(argparse.ArgumentParser):
    """An argparse parser whose usage errors are one line and exit 2.

    Plain argparse prints the whole usage block before the error; drumflow's
    commands print only the error and point at ``--help``.
    """

    def error(self, message: str):  # noqa: D102 - argparse's hook
        self.exit(EXIT_USAGE, f"error: {self.prog}: {message} (see --help)\n")
