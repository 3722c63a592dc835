"""The console entry points' shared ending: exit codes instead of tracebacks."""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Callable

from gantry.errors import INTERRUPTED


def run(main: Callable[[], int]) -> None:
    """Exit with ``main()``'s code; a package error (:class:`gantry.errors.GantryError`,
    :class:`rl.errors.RLError`) that the command did not catch is one line and exit 2,
    Ctrl-C is exit 130 with one line, and a reader that closes the pipe (``gantry-sim
    ... | head -1``) ends the command quietly."""
    from gantry.errors import GantryError
    from rl.errors import RLError

    try:
        code = main()
        sys.stdout.flush()
    except (GantryError, RLError) as error:  # what a command did not catch itself
        print(f"error: {error}", file=sys.stderr)
        code = 2
    except KeyboardInterrupt:
        print("\ninterrupted", file=sys.stderr)
        code = INTERRUPTED
    except BrokenPipeError:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 1
    # The work is done (or given up); a Ctrl-C during the interpreter's shutdown would
    # only print a traceback from some library's exit hook.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.exit(code)


def run_command(module: str, name: str) -> None:
    """:func:`run` of ``module.name``, imported inside it, so that a Ctrl-C while numpy,
    scipy or torch load is exit 130 with one line too."""

    def main() -> int:
        import importlib

        function: Callable[[], int] = getattr(importlib.import_module(module), name)
        return function()

    run(main)
