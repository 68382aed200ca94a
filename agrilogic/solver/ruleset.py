"""The rule files in ``asp/``: discovery, user overrides, and the programs built from them.

A :class:`RuleSet` is built once (files parsed to clingo ASTs, every check's
location found in the parsed program) and then solved many times: each call of
:meth:`RuleSet.solve` makes a fresh clingo control, adds the parsed statements
and the given facts, grounds and returns the shown atoms.

User rules (:mod:`agrilogic.solver.rule_sources`): a ``--rules DIR_OR_FILE`` file is added to the
programs that check validity (the verifier, the solver planner, ``why``, fixes), whatever its name;
one named like a packaged file is refused. ``--replace-rules NAME=FILE`` replaces the packaged file
NAME (e.g. ``verify/show.lp``) in every program it belongs to. A user file may not redefine a
packaged ``#const`` (:func:`agrilogic.solver.consts.refuse_redefinitions`) nor hold a ``#program`` part
that is never grounded (:func:`agrilogic.solver.rule_parse.parse_rule_file`).

The parts it is built from, one module each: :mod:`agrilogic.solver.rule_parse` (one file parsed,
what a statement's head is, a rule's text), :mod:`agrilogic.solver.clingo_log` (clingo's messages as
RulesError with file:line), :mod:`agrilogic.solver.grounding` (:class:`~agrilogic.solver.grounding.Grounded`,
a control ready to ground and solve), :mod:`agrilogic.solver.check_docs` (what each violation code
means, its message template) and :mod:`agrilogic.solver.vocabulary` (the ontology as ``vocab/2``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import clingo
from clingo import ast

from agrilogic.errors import RulesError
from agrilogic.solver import consts as const_check
from agrilogic.solver.check_docs import CheckInfo, collect_checks
from agrilogic.solver.clingo_log import ClingoLog
from agrilogic.solver.grounding import Grounded, const_args
from agrilogic.solver.rule_parse import BASE_ONLY, RuleFile, head_name, parse_rule_file, program_parts, source_lines
from agrilogic.solver.rule_sources import Deadline, Source, discover, gather
from agrilogic.solver.solve_bound import DEFAULT_SOLVE_TIMEOUT_S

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


def packaged_dir() -> Path:
    """The installed ``asp/`` folder."""
    return Path(str(resources.files("agrilogic.asp")))


def _in_group(name: str, group: str) -> bool:
    return any(name == pre or (pre.endswith("/") and name.startswith(pre)) for pre in GROUPS[group])


@dataclass(frozen=True)
class RuleSet:
    """The parsed rule files, ready to ground."""

    files: tuple[RuleFile, ...]
    groups: Mapping[str, tuple[str, ...]]  # group -> logical names
    consts: tuple[str, ...] = ()
    #: bound on each grounding and each solve [s] (``--solve-timeout``); None = unbounded
    solve_timeout_s: float | None = DEFAULT_SOLVE_TIMEOUT_S
    #: per group: the statements to ground, and the documented checks (filled on first use)
    _programs: dict[str, tuple[ast.AST, ...]] = field(default_factory=dict, compare=False, repr=False)
    _check_docs: dict[str, Mapping[str, CheckInfo]] = field(default_factory=dict, compare=False, repr=False)

    @staticmethod
    def load(
        extra: Sequence[str | Path] = (), consts: Sequence[str] = (),
        solve_timeout_s: float | None = DEFAULT_SOLVE_TIMEOUT_S, replace: Sequence[str] = (),
    ) -> RuleSet:
        """Load the packaged rules, add the user's ``--rules`` paths and apply ``--replace-rules``.

        ``replace`` items are ``NAME=FILE`` (NAME a packaged file, e.g. ``verify/show.lp``).
        ``consts`` (``-c NAME=VALUE``) are checked against the rules' ``#const`` statements
        (:mod:`agrilogic.solver.consts`); ``solve_timeout_s`` bounds the loading itself, each grounding
        and each solve. Loading is linear in the number of files, and bounded in files and bytes
        (:mod:`agrilogic.solver.rule_sources`).

        Raises:
            RulesError: a rule file is missing, malformed, named like a packaged one, redefines a
                packaged ``#const`` or holds a part other than ``base``; a bound is exceeded; a
                ``-c`` item names no ``#const`` or has a value of the wrong kind or range.
            SolveTimeout: loading ran past ``solve_timeout_s``.
        """
        if solve_timeout_s is not None and not 0 < solve_timeout_s < float("inf"):
            raise RulesError(f"--solve-timeout must be a number of seconds > 0, got {solve_timeout_s}")
        deadline = Deadline(solve_timeout_s)
        packaged = discover(packaged_dir())
        sources = gather(packaged, extra, replace, deadline)
        files = tuple(_parse(s, packaged, n, len(sources), deadline) for n, s in enumerate(sources))
        const_check.refuse_redefinitions(
            (f.display, f.origin != "packaged", f.statements)
            for f in sorted(files, key=lambda f: f.origin != "packaged"))
        added = {f.name for f in files if f.origin == "user"}
        groups = {
            g: tuple(f.name for f in files if _in_group(f.name, g) or (g in USER_GROUPS and f.name in added))
            for g in GROUPS
        }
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
        log = ClingoLog({str(f.path): f.display for f in files})
        with log.guard(f"clingo failed on the {group} program"):
            ctl = clingo.Control([*const_args(self.consts), *extra_args, "--warn=none"], logger=log, message_limit=5)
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
                head = head_name(stmt)
                if head is None or head[0] != predicate or not head[1]:
                    continue
                first = head[1][0]
                name = first.name if first.ast_type == ast.ASTType.Function else str(first)
                if name == key:
                    loc = stmt.location
                    out.append((f"{f.display}:{loc.begin.line}", source_lines(f.path, loc.begin.line, loc.end.line)))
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


def _grounded_statements(rules: RuleSet, group: str) -> tuple[ast.AST, ...]:
    """The statements to ground. The verifier reads the ``violation_kind/4`` documentation
    facts statically (see :func:`_checks`), so its program leaves them out; the programs
    that search over plans need them (error_code/1 in generate.lp)."""
    if group not in rules._programs:
        rules._programs[group] = tuple(
            s for f in rules.program(group) for s in f.statements
            if group != "verify" or (head_name(s) or ("",))[0] != "violation_kind" or s.body
        )
    return rules._programs[group]


def _checks(rules: RuleSet, group: str) -> Mapping[str, CheckInfo]:
    """:func:`agrilogic.solver.check_docs.collect_checks` of a program, once per rule set."""
    if group in rules._check_docs:
        return rules._check_docs[group]
    out = collect_checks(rules.program(group))
    rules._check_docs[group] = out
    return out


def _parse(source: Source, packaged: Mapping[str, Path], n: int, total: int, deadline: Deadline) -> RuleFile:
    """One rule file parsed, under the loading deadline. An added file may hold only the base part;
    a replacement the parts of the packaged file it replaces (the planners ground those by name)."""
    deadline.check(f"loading the rules ({n} of {total} files parsed)")
    parts = None
    if source.origin == "user":
        parts = BASE_ONLY
    elif source.origin == "replacement":
        original = packaged[source.name]
        parts = program_parts(parse_rule_file(original, f"asp/{source.name}"))
    statements = parse_rule_file(source.path, source.display, parts)
    return RuleFile(source.name, source.display, source.path, statements, source.origin, source.replaces)
