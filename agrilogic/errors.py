"""Typed exceptions: one root, one subclass per stage, each carrying its diagnostics.

Every command line turns an :class:`AgrilogicError` into one line on stderr and its
``exit_code`` (2) through :func:`agrilogic.cli.exit_codes.run_command`; nothing here is ever shown
as a traceback.
"""

from __future__ import annotations

import re

#: Characters a terminal would act on (C0 controls but tab/newline/CR, DEL, C1 controls): ESC
#: starts a colour or cursor sequence, BEL rings. :func:`printable` writes them as ``\xNN``.
_TERMINAL_CONTROL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f]")


def printable(text: str) -> str:
    r"""``text`` with every terminal control character written as ``\xNN`` (ESC, BEL, NUL, C1 ...).

    Everything a user sees on a terminal that came from outside (a server's reply, a model's
    output, a file's name) goes through this, so no byte of it can move the cursor, recolour
    the screen or ring the bell; a backslash itself is left as it is.
    """
    return _TERMINAL_CONTROL.sub(lambda m: f"\\x{ord(m.group()):02x}", text)


def one_line(text: str) -> str:
    """``text`` on one line: whitespace runs as one space, control characters escaped (:func:`printable`)."""
    return printable(" ".join(text.split()))


class AgrilogicError(Exception):
    """Root of every error the tools raise on purpose."""

    exit_code: int = 2

    def one_line(self) -> str:
        """The message the CLI prints, on a single line, with no terminal control character."""
        return one_line(str(self))


class InputError(AgrilogicError):
    """A file the user gave could not be used (missing, unreadable, malformed JSON)."""

    def __init__(self, where: str, problem: str) -> None:
        self.where = where
        self.problem = problem
        super().__init__(f"{where}: {problem}")


class UnknownTokenError(InputError):
    """A token outside the ontology's vocabulary; names the token, where it was, and the vocabulary."""

    def __init__(self, where: str, token: object, kind: str, vocabulary: tuple[str, ...]) -> None:
        self.token = token
        self.kind = kind
        self.vocabulary = vocabulary
        super().__init__(
            where, f"unknown {kind} {token!r} (expected one of: {', '.join(vocabulary)})"
        )


class SceneError(InputError):
    """A scene graph that breaks the scene contract (duplicate ids, dangling relations, bad boxes)."""


class PlanFormatError(InputError):
    """A plan file that is not JSON at all (schema problems are violations, not errors)."""


class OntologyError(AgrilogicError):
    """The ontology YAML itself is malformed."""


class RulesError(AgrilogicError):
    """A rule file could not be loaded or grounded; carries clingo's file:line when it has one."""

    def __init__(self, message: str, location: str | None = None) -> None:
        self.location = location
        super().__init__(f"{location}: {message}" if location else message)


class BackendError(AgrilogicError):
    """A planner backend (language model, solver, motion stack) failed or is unavailable."""


class SolveTimeout(RulesError):
    """A grounding or a solve ran past ``--solve-timeout``; names the program part that ran.

    Attributes:
        what: the call that was stopped, e.g. "grounding the planner program (part base; ...)".
        timeout_s: the bound [s].
    """

    def __init__(self, what: str, timeout_s: float) -> None:
        self.what = what
        self.timeout_s = timeout_s
        super().__init__(
            f"{what} ran past the {timeout_s:g} s bound (--solve-timeout); the rules, the -c constants "
            "or the scene make the program too large: shrink them, or raise --solve-timeout"
        )
