"""Typed exceptions: one root, one subclass per stage, each carrying its diagnostics.

Every command line turns an :class:`AgrilogicError` into one line on stderr and its
``exit_code`` (2) through :func:`agrilogic.exit_codes.run_command`; nothing here is ever shown
as a traceback.
"""

from __future__ import annotations


class AgrilogicError(Exception):
    """Root of every error the tools raise on purpose."""

    exit_code: int = 2

    def one_line(self) -> str:
        """The message the CLI prints, on a single line."""
        return " ".join(str(self).split())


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
