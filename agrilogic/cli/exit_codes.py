"""The one mapping from an outcome to an exit code and a line on stderr, for every command line.

``agrilogic ...`` (:mod:`agrilogic.cli`) and ``python -m perception.cli sgg ...``
(:mod:`perception.cli`) both run their command through :func:`run_command`, so a domain error
reads and exits the same wherever it is raised (pypa/build's shape: one handler turns every
typed error into one line and an exit code, and bad input never shows a traceback).
"""

from __future__ import annotations

import argparse
import errno
import io
import os
import sys
import traceback
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

from agrilogic.errors import AgrilogicError, one_line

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

#: errno values of an output that cannot take what is written: full, over quota, too large, read-only.
_OUTPUT_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS})
#: errno values of a path the user's file system makes unusable: a file where a folder belongs (or the
#: reverse), no permission, a loop of links. Only with the path named: the line says which.
_PATH_ERRNOS = frozenset({errno.EEXIST, errno.ENOTDIR, errno.EISDIR, errno.EACCES, errno.EPERM, errno.ELOOP})

#: What every command's ``--help`` says about its exit codes.
EPILOG = ("Exit codes: 0 ok/valid, 1 invalid plan or planning failure, 2 unusable input, "
          "3 internal error, 4 re-observe (--confidence).")


def error_line(exc: AgrilogicError) -> str:
    """The one line on stderr for a domain error (no newline)."""
    return f"agrilogic: error: {exc.one_line()}"


def _short_path(name: object) -> str:
    text = ascii(os.fsdecode(name)) if isinstance(name, str | bytes) else repr(name)
    return text if len(text) <= 80 else text[:60] + "..." + text[-12:]


def os_error_line(exc: OSError) -> str | None:
    """The one line for an OSError that is the user's input or machine, not a bug; None otherwise.

    A path component over 255 bytes (ENAMETOOLONG, from any path option) and a full, too-small
    or read-only output (ENOSPC, EDQUOT, EFBIG, EROFS; ``> /dev/full`` among them), and a named path
    the file system refuses (a file where a folder belongs, no permission, a loop of links) are
    unusable input: they end in exit 2 wherever the path was opened.
    """
    if exc.errno == errno.ENAMETOOLONG:
        where = _short_path(exc.filename) if exc.filename is not None else "a path"
        return (f"agrilogic: error: {where}: a path component is longer than the file system allows "
                f"(255 bytes; {exc.strerror})")
    if exc.errno in _OUTPUT_ERRNOS:
        where = _short_path(exc.filename) if exc.filename is not None else "the output"
        return f"agrilogic: error: cannot write {where} ({exc.strerror})"
    if exc.errno in _PATH_ERRNOS and exc.filename is not None:
        return f"agrilogic: error: {_short_path(exc.filename)}: cannot use this path ({exc.strerror})"
    return None


class OutputClosed(AgrilogicError):
    """Standard output is not open at all (``agrilogic facts X >&-``): the command's first write fails."""

    def __init__(self) -> None:
        super().__init__("cannot write the output (standard output is closed)")


class _ClosedStdout(io.TextIOBase):
    """What ``sys.stdout`` is while file descriptor 1 is closed (Python sets it to None)."""

    def write(self, _text: str) -> int:
        raise OutputClosed()


def _flush_stdout() -> None:
    """Write out what the command left buffered, so a failure to do so is the command's."""
    sys.stdout.flush()


def _silence_stdout() -> None:
    """Point standard output at /dev/null after the reader went away, so the interpreter's
    last flush at exit finds nowhere to fail ("Exception ignored ... BrokenPipeError")."""
    stdout = sys.__stdout__
    if stdout is None or sys.stdout is not stdout:
        return  # redirected in-process (a test's capture): the interpreter will not flush it
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # no real file descriptor (captured in tests)
        pass


def run_command(command: Callable[[], int]) -> int:
    """Run one command; return its exit code, never raising for bad input.

    Raises nothing: an :class:`AgrilogicError` becomes :func:`error_line` and its ``exit_code``
    (2 unless the error says otherwise); Ctrl-C ``agrilogic: interrupted`` and 130; a closed
    pipe on standard output (``| head -c1``) 0 and nothing on stderr (the reader had what it
    wanted, as with ``yes | head``); no standard output at all (``>&-``) one line and 2 at the
    first write; an :func:`os_error_line` OSError (a path component over 255 bytes, a full or
    read-only output: ``> /dev/full``) that line and 2; any other exception one line naming it
    and 3 (with the traceback when ``AGRILOGIC_DEBUG`` is set).
    """
    if sys.stdout is None:
        sys.stdout = _ClosedStdout()
    try:
        code = int(command())
        _flush_stdout()
        return code
    except AgrilogicError as exc:
        print(error_line(exc), file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("agrilogic: interrupted", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:
        _silence_stdout()
        return OK
    except OSError as exc:
        line = os_error_line(exc)
        if line is None:
            return _internal(exc)
        _silence_stdout()  # what is still buffered cannot be written either
        print(line, file=sys.stderr)
        return USAGE
    except Exception as exc:  # a bug, not bad input: say so in one line
        return _internal(exc)


def _internal(exc: BaseException) -> int:
    if os.environ.get("AGRILOGIC_DEBUG"):
        traceback.print_exc()
    print(f"agrilogic: internal error: {type(exc).__name__}: {one_line(str(exc))} "
          "(set AGRILOGIC_DEBUG=1 for the traceback)", file=sys.stderr)
    return INTERNAL


def _usage_error(parser: argparse.ArgumentParser, message: str) -> NoReturn:
    """argparse's ``error``, on one line: ``PROG: error: MESSAGE`` and exit 2, without the usage block
    argparse prints first (``--help`` shows it)."""
    parser.exit(USAGE, f"{parser.prog}: error: {one_line(message)}\n")


def one_line_usage_errors(parser: argparse.ArgumentParser) -> argparse.ArgumentParser:
    """Make ``parser`` and every sub-command's parser under it report a usage error in one line."""
    parser.error = lambda message: _usage_error(parser, message)  # type: ignore[method-assign]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in set(action.choices.values()):
                one_line_usage_errors(sub)
    return parser


def run_parser(parser: argparse.ArgumentParser, argv: Sequence[str] | None) -> int:
    """Parse ``argv`` and run the chosen sub-command's ``func(args)`` through :func:`run_command`.

    A usage error is one line (:func:`one_line_usage_errors`) and returns argparse's exit code 2,
    ``--help`` returns 0.
    """
    one_line_usage_errors(parser)
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its usage line
        return int(exc.code or 0)
    saved = warnings.formatwarning
    warnings.formatwarning = _one_line_warning  # a library's warning (torch, torchvision) is one line too
    try:
        return run_command(lambda: args.func(args))
    finally:
        warnings.formatwarning = saved


def _one_line_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                      line: str | None = None) -> str:
    """A Python warning as ``agrilogic: warning: CATEGORY: MESSAGE (FILE:LINE)`` on one line (Python's own
    format adds the source line below, and a library's message may span several)."""
    return f"agrilogic: warning: {category.__name__}: {one_line(str(message))} ({Path(filename).name}:{lineno})\n"
