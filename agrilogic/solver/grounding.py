"""A clingo control of one program, ready to ground and solve, with clingo's errors as RulesError.

:meth:`agrilogic.solver.ruleset.RuleSet.control` builds a :class:`Grounded` (the program's parsed
statements and the FACTs added, nothing grounded yet); the caller grounds it, then solves once
or many times (multi-shot: the ASP planner, ``why``, minimal cores). Each grounding and each
solve runs under the ``--solve-timeout`` bound (:mod:`agrilogic.solver.solve_bound`).
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import clingo

from agrilogic.errors import RulesError
from agrilogic.solver.clingo_log import ClingoLog
from agrilogic.solver.solve_bound import bounded

_CONST = re.compile(r"^([a-z_][A-Za-z0-9_]*)=(-?[0-9]+|[a-z][A-Za-z0-9_]*)$")


def const_args(consts: Iterable[str]) -> list[str]:
    """clingo's ``-c NAME=VALUE`` arguments for the (already checked) ``--const`` items.

    Raises:
        RulesError: an item is not NAME=VALUE with an integer or lower-case symbol value.
    """
    args: list[str] = []
    for item in consts:
        if not _CONST.match(item.strip()):
            raise RulesError(f"bad constant {item!r}: expected NAME=VALUE with an integer or lower-case symbol")
        args += ["-c", item.strip()]
    return args


@dataclass
class Grounded:
    """A clingo control of one program, with clingo's messages turned into RulesError."""

    ctl: clingo.Control
    log: ClingoLog
    group: str
    timeout_s: float | None = None
    files: tuple[str, ...] = ()

    def _what(self, verb: str, parts: Sequence[tuple[str, Sequence[clingo.Symbol]]] = ()) -> str:
        named = ", ".join(f"{n}({','.join(map(str, a))})" if a else n for n, a in parts)
        where = f"part {named}; " if parts else ""
        return f"{verb} the {self.group} program ({where}files {', '.join(self.files)})"

    def ground(self, parts: Sequence[tuple[str, Sequence[clingo.Symbol]]]) -> None:
        with self.log.guard(f"clingo failed to ground the {self.group} program"):
            bounded(lambda: self.ctl.ground(parts), self.timeout_s, self._what("grounding", parts))

    def models(
        self, limit: int = 0, assumptions: Sequence[tuple[clingo.Symbol, bool]] = (), optimal_only: bool = False
    ) -> list[tuple[list[clingo.Symbol], list[int]]]:
        """Solve; return (shown atoms, cost) per model in the order found (the last is optimal)."""
        out: list[tuple[list[clingo.Symbol], list[int]]] = []

        def run() -> None:
            with self.ctl.solve(yield_=True, assumptions=list(assumptions)) as handle:
                for model in handle:
                    out.append((list(model.symbols(shown=True)), list(model.cost)))
                    if limit and len(out) >= limit and not optimal_only:
                        break

        with self.log.guard(f"clingo failed to solve the {self.group} program"):
            bounded(run, self.timeout_s, self._what("solving"), self.ctl.interrupt)
        return out

    def core(self, assumptions: Sequence[tuple[clingo.Symbol, bool]]) -> list[int] | None:
        """Solve under assumptions; None when satisfiable, else clingo's (not minimal) core."""
        found: list[int] | None = None

        def on_core(core: Sequence[int]) -> None:
            nonlocal found
            found = list(core)

        with self.log.guard(f"clingo failed to solve the {self.group} program"):
            result = bounded(lambda: self.ctl.solve(assumptions=list(assumptions), on_core=on_core),
                             self.timeout_s, self._what("solving"), self.ctl.interrupt)
        return None if result.satisfiable else (found or [])
