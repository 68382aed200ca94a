"""``-c NAME=VALUE``: checked against the ``#const`` statements of the rules before anything runs.

clingo takes any ``-c`` silently: an unknown name (``-c delta_lef=99``) does nothing, a
symbol where the rules compare numbers (``-c delta_leaf=abc``) turns a comparison false
(prune became idle), and an integer past 32 bits wraps (``-c delta_leaf=4294967299`` acted
as 3).  Here the name must be a ``#const`` of the loaded rules (packaged or ``--rules``), and
the value must have the kind of its default — an integer within clingo's 32-bit range, or a
lower-case symbol — or the command stops with one line naming the known constants.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

from clingo import ast

from agrilogic.errors import RulesError

#: clingo's integers are 32-bit signed.
INT_MIN, INT_MAX = -(2**31), 2**31 - 1
_ITEM = re.compile(r"^([a-z_][A-Za-z0-9_]*)=(.*)$")
_INT = re.compile(r"^[+-]?[0-9]+$")
_SYMBOL = re.compile(r"^[a-z][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class ConstDef:
    """One ``#const NAME = DEFAULT.`` of the rules: the default's kind and where it is."""

    name: str
    default: str
    kind: str  # "integer" | "symbol" | "term"
    where: str  # file:line


def _kind(term: ast.AST) -> str:
    if term.ast_type == ast.ASTType.SymbolicTerm:
        sym = term.symbol
        if sym.type.name == "Number":
            return "integer"
        if sym.type.name == "Function" and not sym.arguments:
            return "symbol"
    if term.ast_type == ast.ASTType.UnaryOperation and term.argument.ast_type == ast.ASTType.SymbolicTerm:
        return "integer" if term.argument.symbol.type.name == "Number" else "term"
    return "term"


def definitions(files: Iterable[tuple[str, Iterable[ast.AST]]]) -> dict[str, ConstDef]:
    """Every ``#const`` of the given (display name, statements) pairs, by name (first one wins)."""
    out: dict[str, ConstDef] = {}
    for display, statements in files:
        for stmt in statements:
            if stmt.ast_type == ast.ASTType.Definition and stmt.name not in out:
                out[stmt.name] = ConstDef(stmt.name, str(stmt.value), _kind(stmt.value),
                                          f"{display}:{stmt.location.begin.line}")
    return out


def refuse_redefinitions(files: Iterable[tuple[str, bool, Iterable[ast.AST]]]) -> None:
    """Refuse a user file's ``#const`` of a name that another file in force already defines.

    ``files``: (display name, whether it is the user's, statements), packaged files first. clingo
    keeps one definition of a constant and ignores the other without a word, so a ``--rules`` file
    holding ``#const delta_leaf = 4.`` beside the packaged ``#const delta_leaf = 3.`` was silently
    ignored. A user file may define constants of its own; a packaged one is changed with ``-c``, or
    by replacing its file (``--replace-rules``), whose definitions then stand alone.

    Raises:
        RulesError: ``file:line: #const NAME is already defined ...``, naming the other definition.
    """
    first: dict[str, ConstDef] = {}
    for display, is_user, statements in files:
        for stmt in statements:
            if stmt.ast_type != ast.ASTType.Definition:
                continue
            where = f"{display}:{stmt.location.begin.line}"
            known = first.get(stmt.name)
            if known is None:
                first[stmt.name] = ConstDef(stmt.name, str(stmt.value), _kind(stmt.value), where)
            elif is_user and (other := known.where.rpartition(":")[0]) != display:
                replace = f" {other.removeprefix('asp/')}=FILE" if other.startswith("asp/") else ""
                raise RulesError(
                    f"#const {stmt.name} is already defined at {known.where} (= {known.default}); clingo would "
                    f"keep one of the two without a word, so a user rules file may not redefine it: change it with "
                    f"-c {stmt.name}=VALUE, or replace that file with --replace-rules{replace}", where)


def _bad(item: str, problem: str) -> RulesError:
    return RulesError(f"bad constant: {problem}", f"-c {item}")


def check(items: Iterable[str], known: Mapping[str, ConstDef]) -> tuple[str, ...]:
    """The ``-c`` items, normalised (``NAME=VALUE``), after checking each against ``known``.

    Raises:
        RulesError: ``-c ITEM: bad constant: problem`` for a malformed item or an unknown name
            (both list the known constants), a value of the wrong kind, or an integer out of
            clingo's 32-bit range.
    """
    names = ", ".join(f"{c.name}={c.default}" for c in sorted(known.values(), key=lambda c: c.name))
    out: list[str] = []
    for raw in items:
        item = raw.strip()
        m = _ITEM.match(item)
        if m is None:
            raise _bad(raw, f"expected NAME=VALUE (known constants: {names})")
        name, value = m.group(1), m.group(2).strip()
        const = known.get(name)
        if const is None:
            raise _bad(item, f"no #const {name} in the rules (known constants: {names})")
        if const.kind == "symbol" and not _SYMBOL.match(value):
            raise _bad(item, f"{name} is a lower-case symbol (default {const.default}, {const.where}); got {value!r}")
        if const.kind == "integer" and not _INT.match(value):
            raise _bad(item, f"{name} is an integer (default {const.default}, {const.where}); got {value!r}")
        if const.kind == "term" and not (_INT.match(value) or _SYMBOL.match(value)):
            raise _bad(item, f"expected an integer or a lower-case symbol, got {value!r}")
        if _INT.match(value):
            number = int(value)
            if not INT_MIN <= number <= INT_MAX:
                raise _bad(item, f"{name} must be a 32-bit integer ({INT_MIN}..{INT_MAX}), got {value}")
            value = str(number)
        out.append(f"{name}={value}")
    return tuple(out)
