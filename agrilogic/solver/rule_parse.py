"""One rule file parsed to clingo ASTs, and what the rest reads off a parsed statement.

Parsing happens once per file (:class:`~agrilogic.solver.ruleset.RuleSet.load`); grounding, the check
documentation (:mod:`agrilogic.solver.check_docs`) and rule locations all work on the parsed
statements, so a location is where clingo itself found the rule.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, field
from pathlib import Path

from clingo import ast

from agrilogic.errors import RulesError
from agrilogic.solver.clingo_log import ClingoLog
from agrilogic.solver.rules_text import check_rules_text


@dataclass(frozen=True)
class RuleFile:
    """One parsed rule file."""

    name: str  # logical name, relative to asp/ (e.g. verify/precondition.lp)
    display: str  # how messages name it (asp/verify/... or the user's path)
    path: Path
    statements: tuple[ast.AST, ...] = field(repr=False)
    #: "packaged" (asp/), "user" (--rules: added) or "replacement" (--replace-rules)
    origin: str = "packaged"
    #: the packaged file a replacement stands in for (asp/verify/show.lp); None otherwise
    replaces: str | None = None


#: The only ``#program`` part a user's added rules file may hold: the one every program grounds.
BASE_ONLY: frozenset[tuple[str, int]] = frozenset({("base", 0)})


def program_parts(statements: Collection[ast.AST]) -> frozenset[tuple[str, int]]:
    """(name, arity) of every ``#program`` part the statements declare (``base`` always)."""
    return BASE_ONLY | {(s.name, len(s.parameters)) for s in statements if s.ast_type == ast.ASTType.Program}


def parse_rule_file(
    path: Path, display: str, parts: Collection[tuple[str, int]] | None = None
) -> tuple[ast.AST, ...]:
    """The statements of one rule file.

    ``parts``: the ``#program`` parts (name, arity) the file may declare; None allows any (the
    packaged files, whose parts the planners ground by name). A part outside ``parts`` would never
    be grounded, so its rules would be silently idle: it is refused.

    Raises:
        RulesError: with ``display:line``, when the text is unsafe (:mod:`agrilogic.solver.rules_text`),
            clingo cannot parse it, it holds a ``#script`` block (rules may not run code) or a
            ``#program`` part outside ``parts``.
    """
    check_rules_text(path, display)
    stmts: list[ast.AST] = []
    log = ClingoLog({str(path): display})
    try:
        ast.parse_files([str(path)], stmts.append, logger=log, message_limit=5)
    except RuntimeError:
        log.raise_first(f"{display}: cannot parse")
    for stmt in stmts:
        if stmt.ast_type == ast.ASTType.Script:
            raise RulesError("#script blocks are not allowed in rules files (rules may not run code)",
                             f"{display}:{stmt.location.begin.line}")
        if parts is not None and stmt.ast_type == ast.ASTType.Program:
            part = (stmt.name, len(stmt.parameters))
            if part not in parts:
                raise RulesError(_part_refusal(stmt, parts), f"{display}:{stmt.location.begin.line}")
    return tuple(stmts)


def _part_refusal(stmt: ast.AST, parts: Collection[tuple[str, int]]) -> str:
    params = f"({', '.join(p.name for p in stmt.parameters)})" if stmt.parameters else ""
    allowed = ", ".join(f"{n}/{a}" for n, a in sorted(parts))
    return (f"#program {stmt.name}{params}. is refused: only the parts {allowed} are grounded here, so its rules "
            "would never run; put them under #program base. (or no #program at all)")


def head_name(stmt: ast.AST) -> tuple[str, list[ast.AST]] | None:
    """(predicate, arguments) of a rule's head atom; None for anything else."""
    if stmt.ast_type != ast.ASTType.Rule or stmt.head.ast_type != ast.ASTType.Literal:
        return None
    atom = stmt.head.atom
    if atom.ast_type != ast.ASTType.SymbolicAtom:
        return None
    sym = atom.symbol
    if sym.ast_type != ast.ASTType.Function:
        return None
    return sym.name, list(sym.arguments)


def source_lines(path: Path, begin: int, end: int) -> str:
    """Lines ``begin``..``end`` (1-based, inclusive) of a rule file: a rule's own text."""
    lines = path.read_text(encoding="utf-8").splitlines()
    return "\n".join(lines[begin - 1 : end])
