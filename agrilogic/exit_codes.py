"""The one mapping from an outcome to an exit code and a line on stderr, for every command line.

``agrilogic ...`` (:mod:`agrilogic.cli`) and ``python -m perception.cli sgg ...``
(:mod:`perception.cli`) both run their command through :func:`run_command`, so a domain error
reads and exits the same wherever it is raised (pypa/build's shape: one handler turns every
typed error into one line and an exit code, and bad input never shows a traceback).
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from collections.abc import Callable, Sequence

from agrilogic.errors import AgrilogicError

#: The plan is valid / the command did what it was asked.
OK = 0
#: The plan is invalid, or planning failed.
INVALID = 1
#: Unusable input (:attr:`AgrilogicError.exit_code`, the default of every domain error).
USAGE = 2
#: An internal error: a bug, not bad input.
INTERNAL = 3
#: Re-observe (``plan --confidence``): the decision rests on an uncertain critical FACT.
REOBSERVE = 4
#: Stopped by Ctrl-C (128 + SIGINT, the shell's convention).
INTERRUPTED = 130

#: What every command's ``--help`` says about its exit codes.
EPILOG = ("Exit codes: 0 ok/valid, 1 invalid plan or planning failure, 2 unusable input, "
          "3 internal error, 4 re-observe (--confidence).")


def error_line(exc: AgrilogicError) -> str:
    """The one line on stderr for a domain error (no newline)."""
    return f"agrilogic: error: {exc.one_line()}"


def run_command(command: Callable[[], int]) -> int:
    """Run one command; return its exit code, never raising for bad input.

    Raises nothing: an :class:`AgrilogicError` becomes :func:`error_line` and its ``exit_code``
    (2 unless the error says otherwise), Ctrl-C ``agrilogic: interrupted`` and 130, a closed
    standard output (``| head``) 0, and any other exception one line naming it and 3 (with the
    traceback when ``AGRILOGIC_DEBUG`` is set).
    """
    try:
        return int(command())
    except AgrilogicError as exc:
        print(error_line(exc), file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("agrilogic: interrupted", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:
        return OK
    except Exception as exc:  # a bug, not bad input: say so in one line
        if os.environ.get("AGRILOGIC_DEBUG"):
            traceback.print_exc()
        print(f"agrilogic: internal error: {type(exc).__name__}: {exc} "
              "(set AGRILOGIC_DEBUG=1 for the traceback)", file=sys.stderr)
        return INTERNAL


def run_parser(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    """Parse ``argv`` and run the chosen sub-command's ``func(args)`` through :func:`run_command`.

    A usage error returns argparse's own exit code (2; it has already printed its usage line),
    ``--help`` returns 0.
    """
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its usage line
        return int(exc.code or 0)
    return run_command(lambda: args.func(args))
