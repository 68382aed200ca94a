"""The rule files in ``asp/``: loading, user overrides, parsing, locations, grounding.

A :class:`RuleSet` is built once (files parsed to clingo ASTs, every check's
location found in the parsed program) and then solved many times: each call of
:meth:`RuleSet.solve` makes a fresh clingo control, adds the parsed statements
and the given facts, grounds and returns the shown atoms.

User rules (``--rules DIR_OR_FILE``, repeatable): a file whose path relative to
the given directory (or whose file name) matches a packaged file replaces it;
any other ``.lp`` file is added to the programs that check validity (the
verifier and the solver planner).
"""

from __future__ import annotations

import re
import string
from collections.abc import Iterable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

import clingo
from clingo import ast

from agrilogic import consts as const_check
from agrilogic.errors import RulesError
from agrilogic.facts import parse_program
from agrilogic.ontology import Ontology
from agrilogic.rules_text import check_rules_text
from agrilogic.solve_bound import DEFAULT_SOLVE_TIMEOUT_S, bounded
from agrilogic.violation import CATEGORIES

#: Which packaged files make up each program (a prefix ending in "/" names a folder).
GROUPS: Mapping[str, tuple[str, ...]] = {
    "verify": ("domain.lp", "verify/"),
    "baseline": ("domain.lp", "agronomy.lp", "baseline.lp"),
    # every valid plan: the verifier's rules + choice rules over the plan (generate.lp)
    "space": ("domain.lp", "verify/", "generate.lp"),
    # the solver planner: the space + agronomic preferences
    "planner": ("domain.lp", "verify/", "generate.lp", "agronomy.lp", "planner.lp"),
    # the plan space with the errors made soft (unavoidable violations)
    "relaxed": ("domain.lp", "verify/", "generate.lp", "relax.lp"),
    # the planner with the errors made soft ('why')
    "why": ("domain.lp", "verify/", "generate.lp", "agronomy.lp", "planner.lp", "relax.lp"),
    # the solver planner, conservative about uncertain critical FACTs
    "planner_conservative": ("domain.lp", "verify/", "generate.lp", "agronomy.lp", "planner.lp", "confidence.lp"),
    # which uncertain FACTs a plan's decision rests on
    "confidence": ("domain.lp", "confidence.lp"),
    # the derived scene notions alone (e.g. which objects must be pushed before an approach)
    "domain": ("domain.lp",),
    # the nearest valid plan to a candidate
    "fix": ("domain.lp", "verify/", "generate.lp", "fix.lp"),
}
#: Programs that user files without a packaged namesake join.
USER_GROUPS = ("verify", "space", "planner", "planner_conservative", "relaxed", "why", "fix")
_CONST = re.compile(r"^([a-z_][A-Za-z0-9_]*)=(-?[0-9]+|[a-z][A-Za-z0-9_]*)$")
_MSG_LOC = re.compile(
    r"^(?P<file>.*?):(?P<line>\d+):(?P<col>\d+)(?:-\d+(?::\d+)?)?: (?P<kind>error|warning|info): (?P<text>.*)$", re.S
)


def packaged_dir() -> Path:
    """The installed ``asp/`` folder."""
    return Path(str(resources.files("agrilogic.asp")))


@dataclass(frozen=True)
class CheckInfo:
    """What a violation code means, from its ``violation_kind/4`` fact and its rule."""

    code: str
    category: str
    severity: str
    template: str
    locations: tuple[str, ...]  # "asp/verify/precondition.lp:42", one per rule
    rule_texts: tuple[str, ...]


@dataclass(frozen=True)
class RuleFile:
    name: str  # logical name, relative to asp/ (e.g. verify/precondition.lp)
    display: str  # how messages name it (asp/verify/... or the user's path)
    path: Path
    statements: tuple[ast.AST, ...] = field(repr=False)


def _discover(root: Path) -> dict[str, Path]:
    return {p.relative_to(root).as_posix(): p for p in sorted(root.rglob("*.lp"))}


def _in_group(name: str, group: str) -> bool:
    return any(name == pre or (pre.endswith("/") and name.startswith(pre)) for pre in GROUPS[group])


class _Log:
    """Collects clingo's messages so errors can be reported with file:line."""

    def __init__(self, names: Mapping[str, str]) -> None:
        self.names = names
        self.errors: list[tuple[str | None, str]] = []

    def __call__(self, code: clingo.MessageCode, message: str) -> None:
        first = message.strip().splitlines()[0] if message.strip() else message
        m = _MSG_LOC.match(first)
        if m is None:
            if "error" in first:
                self.errors.append((None, first))
            return
        if m.group("kind") != "error":
            return
        file = self.names.get(m.group("file"), m.group("file"))
        self.errors.append((f"{file}:{m.group('line')}", m.group("text").strip()))

    @contextmanager
    def guard(self, fallback: str) -> Iterator[None]:
        """Turn a clingo RuntimeError inside the block into RulesError with file:line."""
        try:
            yield
        except RuntimeError:
            self.raise_first(fallback)

    def raise_first(self, fallback: str) -> None:
        if self.errors:
            loc, text = self.errors[0]
            raise RulesError(text, loc)
        raise RulesError(fallback)


def _parse(path: Path, display: str) -> tuple[ast.AST, ...]:
    check_rules_text(path, display)
    stmts: list[ast.AST] = []
    log = _Log({str(path): display})
    try:
        ast.parse_files([str(path)], stmts.append, logger=log, message_limit=5)
    except RuntimeError:
        log.raise_first(f"{display}: cannot parse")
    for stmt in stmts:
        if stmt.ast_type == ast.ASTType.Script:
            raise RulesError("#script blocks are not allowed in rules files (rules may not run code)",
                             f"{display}:{stmt.location.begin.line}")
    return tuple(stmts)


def _head_name(stmt: ast.AST) -> tuple[str, list[ast.AST]] | None:
    if stmt.ast_type != ast.ASTType.Rule or stmt.head.ast_type != ast.ASTType.Literal:
        return None
    atom = stmt.head.atom
    if atom.ast_type != ast.ASTType.SymbolicAtom:
        return None
    sym = atom.symbol
    if sym.ast_type != ast.ASTType.Function:
        return None
    return sym.name, list(sym.arguments)


def _source_lines(path: Path, begin: int, end: int) -> str:
    lines = path.read_text(encoding="utf-8").splitlines()
    return "\n".join(lines[begin - 1 : end])


def _const_args(consts: Iterable[str]) -> list[str]:
    args: list[str] = []
    for item in consts:
        if not _CONST.match(item.strip()):
            raise RulesError(f"bad constant {item!r}: expected NAME=VALUE with an integer or lower-case symbol")
        args += ["-c", item.strip()]
    return args


@dataclass(frozen=True)
class RuleSet:
    """The parsed rule files, ready to ground."""

    files: tuple[RuleFile, ...]
    groups: Mapping[str, tuple[str, ...]]  # group -> logical names
    consts: tuple[str, ...] = ()
    #: bound on each grounding and each solve [s] (``--solve-timeout``); None = unbounded
    solve_timeout_s: float | None = DEFAULT_SOLVE_TIMEOUT_S
    _cache: dict[tuple[str, str], Any] = field(default_factory=dict, compare=False, repr=False)

    @staticmethod
    def load(
        extra: Sequence[str | Path] = (), consts: Sequence[str] = (),
        solve_timeout_s: float | None = DEFAULT_SOLVE_TIMEOUT_S,
    ) -> RuleSet:
        """Load the packaged rules, then apply the user's ``--rules`` paths in order.

        ``consts`` (``-c NAME=VALUE``) are checked against the rules' ``#const`` statements
        (:mod:`agrilogic.consts`); ``solve_timeout_s`` bounds each grounding and solve.

        Raises:
            RulesError: a rule file is missing or malformed, or a ``-c`` item names no ``#const``
                or has a value of the wrong kind or range.
        """
        root = packaged_dir()
        chosen: dict[str, tuple[Path, str]] = {
            name: (path, f"asp/{name}") for name, path in _discover(root).items()
        }
        added: list[str] = []
        for item in extra:
            p = Path(item)
            if p.is_dir():
                entries = [(rel, path, str(path)) for rel, path in _discover(p).items()]
            elif p.is_file():
                entries = [(p.name, p, str(p))]
            else:
                raise RulesError(f"rules path not found: {item}")
            for rel, path, display in entries:
                target = _match(rel, chosen)
                if target is None:
                    target = f"user/{display}"
                    added.append(target)
                chosen[target] = (path, display)
        files = tuple(RuleFile(n, d, p, _parse(p, d)) for n, (p, d) in sorted(chosen.items()))
        groups = {
            g: tuple(f.name for f in files if _in_group(f.name, g) or (g in USER_GROUPS and f.name in added))
            for g in GROUPS
        }
        if solve_timeout_s is not None and not 0 < solve_timeout_s < float("inf"):
            raise RulesError(f"--solve-timeout must be a number of seconds > 0, got {solve_timeout_s}")
        known = const_check.definitions((f.display, f.statements) for f in files)
        rules = RuleSet(files, groups, const_check.check(consts, known), solve_timeout_s)
        rules.checks()  # fail early on a check without a violation_kind
        return rules

    def program(self, group: str) -> tuple[RuleFile, ...]:
        names = set(self.groups[group])
        return tuple(f for f in self.files if f.name in names)

    def checks(self, group: str = "verify") -> Mapping[str, CheckInfo]:
        """Every violation code of a program with its category, template and rule locations."""
        return _checks(self, group)

    def control(
        self, group: str, statements: Sequence[ast.AST], text: str = "", extra_args: Sequence[str] = ()
    ) -> Grounded:
        """Build (not yet ground) a clingo control with ``group``, the parsed FACT statements and text.

        The returned :class:`Grounded` grounds and solves, and turns clingo's errors into
        RulesError with file:line. Use it directly for multi-shot solving.
        """
        files = self.program(group)
        log = _Log({str(f.path): f.display for f in files})
        with log.guard(f"clingo failed on the {group} program"):
            ctl = clingo.Control([*_const_args(self.consts), *extra_args, "--warn=none"], logger=log, message_limit=5)
            with ast.ProgramBuilder(ctl) as builder:
                for stmt in _grounded_statements(self, group):
                    builder.add(stmt)
                for stmt in statements:
                    builder.add(stmt)
            if text:
                ctl.add("base", [], text)
        return Grounded(ctl, log, group, self.solve_timeout_s, tuple(f.display for f in files))

    def locate(self, group: str, predicate: str, key: str) -> tuple[tuple[str, str], ...]:
        """(file:line, rule text) of every rule whose head is ``predicate(key...)`` or ``predicate(key(...))``."""
        out = []
        for f in self.program(group):
            for stmt in f.statements:
                head = _head_name(stmt)
                if head is None or head[0] != predicate or not head[1]:
                    continue
                first = head[1][0]
                name = first.name if first.ast_type == ast.ASTType.Function else str(first)
                if name == key:
                    loc = stmt.location
                    out.append((f"{f.display}:{loc.begin.line}", _source_lines(f.path, loc.begin.line, loc.end.line)))
        return tuple(out)

    def solve(
        self, group: str, statements: Sequence[ast.AST], text: str = "", extra_args: Sequence[str] = ()
    ) -> list[clingo.Symbol]:
        """Ground ``group`` with parsed statements (the FACTs) and extra program text.

        Returns the shown atoms of the first model; raises RulesError with file:line on clingo errors.
        """
        g = self.control(group, statements, text, extra_args)
        g.ground([("base", [])])
        models = g.models(limit=1)
        if not models:
            raise RulesError(f"the {group} program has no answer set for this input")
        return models[0][0]


@dataclass
class Grounded:
    """A clingo control of one program, with clingo's messages turned into RulesError."""

    ctl: clingo.Control
    log: _Log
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


def _grounded_statements(rules: RuleSet, group: str) -> tuple[ast.AST, ...]:
    """The statements to ground. The verifier reads the ``violation_kind/4`` documentation
    facts statically (see :func:`_checks`), so its program leaves them out; the programs
    that search over plans need them (error_code/1 in generate.lp)."""
    key = ("program", group)
    if key not in rules._cache:
        rules._cache[key] = tuple(
            s for f in rules.program(group) for s in f.statements
            if group != "verify" or (_head_name(s) or ("",))[0] != "violation_kind" or s.body
        )
    return rules._cache[key]  # type: ignore[no-any-return]


def _checks(rules: RuleSet, group: str) -> Mapping[str, CheckInfo]:
    if ("checks", group) in rules._cache:
        return rules._cache[("checks", group)]  # type: ignore[no-any-return]
    kinds: dict[str, tuple[str, str, str, str]] = {}
    locs: dict[str, list[tuple[str, str]]] = {}
    for f in rules.program(group):
        for stmt in f.statements:
            head = _head_name(stmt)
            if head is None:
                continue
            name, args = head
            if name == "violation_kind" and len(args) == 4 and not stmt.body:
                code, cat, sev, tmpl = (str(a) for a in args)
                where = f"{f.display}:{stmt.location.begin.line}"
                kinds[code] = (cat, sev, _template(tmpl, where), where)
            elif name == "violation" and len(args) == 4:
                loc = stmt.location
                text = _source_lines(f.path, loc.begin.line, loc.end.line)
                locs.setdefault(str(args[0]), []).append((f"{f.display}:{loc.begin.line}", text))
    out: dict[str, CheckInfo] = {}
    for code, found in locs.items():
        if code not in kinds:
            raise RulesError(f"violation code {code} has no violation_kind/4 fact", found[0][0])
        cat, sev, tmpl, where = kinds[code]
        if cat not in CATEGORIES:
            raise RulesError(f"violation_kind of {code}: unknown category {cat!r} (expected one of: "
                             f"{', '.join(CATEGORIES)})", where)
        if sev not in ("error", "warning"):
            raise RulesError(f"violation_kind of {code}: severity must be error or warning, got {sev!r}", where)
        out[code] = CheckInfo(code, cat, sev, tmpl, tuple(x for x, _ in found), tuple(t for _, t in found))
    rules._cache[("checks", group)] = out
    return out


#: The placeholders a violation_kind message template may use.
PLACEHOLDERS = frozenset({"code", "step", "object", "detail", "class", "target"})


def _template(raw: str, where: str) -> str:
    """Unquote a message template and check its {placeholders}."""
    text = raw[1:-1].replace('\\"', '"') if raw.startswith('"') else raw
    try:
        names = {name for _, name, _, _ in string.Formatter().parse(text) if name is not None}
    except ValueError as exc:
        raise RulesError(f"malformed message template ({exc})", where) from None
    unknown = sorted(names - PLACEHOLDERS)
    if unknown:
        raise RulesError(f"message template uses unknown placeholder {{{unknown[0]}}} "
                         f"(allowed: {', '.join(sorted(PLACEHOLDERS))})", where)
    return text


def _match(rel: str, chosen: Mapping[str, Any]) -> str | None:
    if rel in chosen:
        return rel
    same = [name for name in chosen if Path(name).name == Path(rel).name and not name.startswith("user/")]
    return same[0] if len(same) == 1 else None


@lru_cache(maxsize=4)
def vocabulary_program(onto: Ontology) -> tuple[ast.AST, ...]:
    """The vocabulary atoms, parsed once per ontology."""
    return parse_program(vocabulary_atoms(onto))


def vocabulary_atoms(onto: Ontology) -> str:
    """``vocab(Kind, Token).`` for every token of the ontology (the verifier's vocabulary)."""
    rows = [("class", t) for t in onto.classes]
    rows += [("attribute", t) for t in onto.attribute_tokens]
    rows += [("relation", t) for t in onto.relations]
    rows += [("task", t) for t in onto.tasks]
    rows += [("primitive", t) for t in onto.primitives]
    rows += [("arm", t) for t in onto.arms]
    return "".join(f"vocab({k},{t}).\n" for k, t in rows)
