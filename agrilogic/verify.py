"""Ver(.): the plan verifier. JSON Schema first, then the clingo checks in asp/verify/.

The verifier holds no rule of its own: every check is a ``violation/4`` rule in
``asp/verify/*.lp``; this module writes the plan as candidate atoms, grounds the
program with the FACTs, and turns each derived ``violation`` atom into a
:class:`~agrilogic.violation.Violation` with its message template filled in and
its rule location taken from the parsed program.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import clingo

from agrilogic.facts import FactSet
from agrilogic.jsonio import JsonObject, as_object
from agrilogic.ontology import Ontology
from agrilogic.plan import Plan, schema_violations
from agrilogic.solver.check_docs import CheckInfo
from agrilogic.solver.ruleset import RuleSet
from agrilogic.solver.vocabulary import vocabulary_program
from agrilogic.violation import Violation

_INT = re.compile(r"-?\d+")


@dataclass(frozen=True)
class CheckResult:
    """The verdict on one plan.

    Attributes:
        valid: no error-severity violation.
        hallucination: some ``fact`` violation (C_fact failed: the plan cites a non-FACT).
        violations: errors and warnings, in a stable order.
        support: (claim, FACT) pairs the plan rests on (see asp/verify/support.lp).
        plan: the typed plan when it passed the schema, else None.
    """

    valid: bool
    hallucination: bool
    violations: tuple[Violation, ...]
    support: tuple[tuple[str, str], ...] = ()
    plan: Plan | None = None

    @property
    def errors(self) -> tuple[Violation, ...]:
        return tuple(v for v in self.violations if v.is_error)

    def to_json(self) -> JsonObject:
        return {
            "valid": self.valid,
            "hallucination": self.hallucination,
            "violations": [as_object(v.to_json()) for v in self.violations],
        }


def _objects(obj: clingo.Symbol, detail: clingo.Symbol) -> tuple[int, ...]:
    ids: list[int] = []
    if obj.type == clingo.SymbolType.Number:
        ids.append(obj.number)
    if detail.type == clingo.SymbolType.Function and detail.name in ("obj", "attr", "rel", "target"):
        for k, arg in enumerate(detail.arguments):
            if arg.type == clingo.SymbolType.Number and not (detail.name == "rel" and k == 1):
                ids.append(arg.number)
    return tuple(dict.fromkeys(ids))


def _with_target(term: clingo.Symbol, target_id: int | None) -> clingo.Symbol:
    """Write the plan's target id in place of the constant ``target`` inside a detail term.

    Without recursing: a user rule's detail term may be nested any depth (500 levels were a
    RecursionError, exit 3); the term is rebuilt bottom-up from an explicit stack.
    """
    if target_id is None or "target" not in str(term):
        return term
    done: list[clingo.Symbol] = []
    stack: list[tuple[clingo.Symbol, bool]] = [(term, False)]
    while stack:
        item, built = stack.pop()
        if item.type != clingo.SymbolType.Function:
            done.append(item)
        elif item.name == "target" and not item.arguments:
            done.append(clingo.Number(target_id))
        elif not built:
            stack.append((item, True))
            stack.extend((a, False) for a in reversed(item.arguments))
        else:
            n = len(item.arguments)
            args = done[len(done) - n:]
            del done[len(done) - n:]
            done.append(clingo.Function(item.name, args, item.positive))
    return done[0]


class Verifier:
    """Checks plans against a FACT set with the rules of a :class:`RuleSet`."""

    def __init__(self, rules: RuleSet | None = None, onto: Ontology | None = None) -> None:
        self.rules = rules or RuleSet.load()
        self.onto = onto or Ontology.load()
        self._vocab = vocabulary_program(self.onto)
        self._checks = self.rules.checks("verify")

    def check(self, facts: FactSet, plan: object, extra: Sequence[Violation] = ()) -> CheckResult:
        """Verify a plan given as parsed JSON (any value: a non-object is a schema violation).

        Args:
            facts: the closed FACT set F of the scene.
            plan: the candidate plan as parsed JSON (a typed :class:`Plan` goes to :meth:`check_plan`).
            extra: violations from outside the rules (e.g. the feasibility gate) to merge in.
        """
        if isinstance(plan, Plan):
            return self.check_plan(facts, plan, extra)
        schema = schema_violations(plan, self.onto)
        if schema:
            return self._result(schema + tuple(extra), (), None)
        assert isinstance(plan, dict)  # the schema admits only an object
        return self._check_rules(facts, Plan.from_json(plan), extra)

    def check_plan(self, facts: FactSet, plan: Plan, extra: Sequence[Violation] = ()) -> CheckResult:
        """Verify a typed plan: its schema bounds first (a planner's plan can still break one, e.g. a
        displacement over 1 m set with ``-c``), then the clingo checks."""
        schema = schema_violations(plan.to_json(), self.onto)
        if schema:
            return self._result(schema + tuple(extra), (), None)
        return self._check_rules(facts, plan, extra)

    def merged(self, check: CheckResult, extra: Sequence[Violation]) -> CheckResult:
        """``check`` with violations from outside the rules (the feasibility gate) merged in, as
        :meth:`check` with ``extra`` would give, without solving the checks again."""
        if not extra:
            return check
        return self._result(check.violations + tuple(extra), check.support, check.plan)

    def _check_rules(self, facts: FactSet, plan: Plan, extra: Sequence[Violation]) -> CheckResult:
        candidates = "".join(f"{a}.\n" for a in plan.candidate_atoms())
        shown = self.rules.solve("verify", facts.statements + self._vocab, candidates)
        violations: list[Violation] = []
        support: list[tuple[str, str]] = []
        for sym in shown:
            if sym.name == "violation" and len(sym.arguments) == 4:
                violations.append(self._violation(sym, facts, plan))
            elif sym.name == "support" and len(sym.arguments) == 2:
                support.append((str(sym.arguments[0]), str(sym.arguments[1])))
        violations.extend(extra)
        return self._result(tuple(violations), tuple(sorted(support)), plan)

    def _violation(self, sym: clingo.Symbol, facts: FactSet, plan: Plan) -> Violation:
        code_sym, step_sym, obj_sym, detail_sym = sym.arguments
        code = str(code_sym)
        info = self._checks.get(code) or CheckInfo(code, "precondition", "error", "{code} {object} {detail}", (), ())
        step = step_sym.number if step_sym.type == clingo.SymbolType.Number and step_sym.number > 0 else None
        obj = str(obj_sym)
        fact = facts.object(obj_sym.number) if obj_sym.type == clingo.SymbolType.Number else None
        detail = None if str(detail_sym) == "none" else str(_with_target(detail_sym, plan.target_id))
        fields = {
            "code": code, "step": step if step is not None else "-", "object": obj,
            "detail": detail or "", "class": fact.cls if fact else "unknown",
            "target": "null" if plan.target_id is None else plan.target_id,
        }
        message = info.template.format(**fields)
        return Violation(
            category=info.category,  # type: ignore[arg-type]
            severity=info.severity,  # type: ignore[arg-type]
            code=code, message=message, objects=_objects(obj_sym, _with_target(detail_sym, plan.target_id)),
            rule=info.locations[0] if info.locations else "", step=step, detail=detail,
        )

    @staticmethod
    def _result(
        violations: tuple[Violation, ...], support: tuple[tuple[str, str], ...], plan: Plan | None
    ) -> CheckResult:
        order = {c: k for k, c in enumerate(("schema", "fact", "precondition", "sequence", "feasibility"))}
        ordered = tuple(
            sorted(violations, key=lambda v: (order[v.category], v.step or 0, v.code, v.objects, v.message))
        )
        return CheckResult(
            valid=not any(v.is_error for v in ordered),
            hallucination=any(v.category == "fact" for v in ordered),
            violations=ordered,
            support=support,
            plan=plan,
        )
