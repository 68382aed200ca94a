"""Deep explanations from the solver: minimal unsatisfiable claims, the nearest valid plan, 'why not'.

All three run the plan-space programs (generate.lp + the verifier's rules), so
validity keeps its one definition: a claim set is inconsistent, a fix is valid
and a decision is excluded exactly when asp/ says so.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import clingo
from clingo import ast

from agrilogic.errors import InputError
from agrilogic.facts import FactSet
from agrilogic.jsonio import JsonObject, JsonValue, as_object
from agrilogic.ontology import Ontology
from agrilogic.plan import Plan, schema_violations
from agrilogic.planners.base import FeasibilityCallback
from agrilogic.planners.solved import plan_from_symbols
from agrilogic.solver.grounding import Grounded
from agrilogic.solver.ruleset import RuleSet
from agrilogic.solver.vocabulary import vocabulary_program
from agrilogic.verify import Verifier
from agrilogic.violation import Violation
from agrilogic.why import WhyAnswer, why


@dataclass(frozen=True)
class Claim:
    """One claim of a plan, as the atom the plan space assumes for it."""

    label: str  # e.g. "task=harvest", "step 2: push secondary 7", "evidence rel(1,occluded,2)"
    atom: clingo.Symbol


def claims_of(plan: Plan) -> tuple[Claim, ...]:
    """Every claim of the plan: task, target, cooperation, each action, each evidence item."""
    fn, num = clingo.Function, clingo.Number
    out = [Claim(f"task={plan.task}", fn("cand_task", [fn(plan.task)]))]
    if plan.target_id is None:
        out.append(Claim("target_id=null", fn("cand_no_target")))
    else:
        out.append(Claim(f"target_id={plan.target_id}", fn("cand_target", [num(plan.target_id)])))
    out.append(Claim(f"cooperation={str(plan.cooperation).lower()}", fn("cand_coop", [num(int(plan.cooperation))])))
    for sym in plan.candidate_atoms():
        if sym.name == "cand_action":
            k, p, a, i = sym.arguments
            out.append(Claim(f"step {k}: {p} {a} object {i}", sym))
    n = len(plan.actions)
    out.append(Claim(f"the sequence ends after {n} action{'s' if n != 1 else ''}", fn("plan_length", [num(n)])))
    for sym in plan.candidate_atoms():
        if sym.name == "cand_action":
            continue
        elif sym.name == "cand_displacement":
            k, d = sym.arguments
            out.append(Claim(f"step {k}: displacement {d.number / 1000:.3f} m", sym))
        elif sym.name == "cand_evidence_attr":
            i, t = sym.arguments
            out.append(Claim(f"evidence attr({i},{t})", sym))
        elif sym.name == "cand_evidence_rel":
            i, r, j = sym.arguments
            out.append(Claim(f"evidence rel({i},{r},{j})", sym))
    return tuple(out)


def _claimed(plan: Plan) -> str:
    """claimed_* facts that widen the plan space's domains to hold this plan."""
    lines = []
    ids = {plan.target_id} if plan.target_id is not None else set()
    ids |= {a.object_id for a in plan.actions}
    ids |= {i for i, _ in plan.evidence_attributes}
    ids |= {i for i, _, _ in plan.evidence_relations} | {j for _, _, j in plan.evidence_relations}
    lines += [f"claimed_obj({i})." for i in sorted(ids)]
    for sym in plan.candidate_atoms():
        if sym.name == "cand_evidence_attr":
            lines.append(f"claimed_attr({sym.arguments[0]},{sym.arguments[1]}).")
        elif sym.name == "cand_evidence_rel":
            lines.append("claimed_rel({},{},{}).".format(*sym.arguments))
        elif sym.name == "cand_displacement":
            lines.append("claimed_displacement({},{}).".format(*sym.arguments))
        elif sym.name == "cand_action":
            lines.append("claimed_action({},{},{},{}).".format(*sym.arguments))
    return "\n".join(lines) + "\n"


def _typed(plan_json: object) -> Plan:
    if isinstance(plan_json, Plan):
        return plan_json
    bad = schema_violations(plan_json)
    if bad:
        raise InputError("plan", f"the plan fails its JSON Schema ({bad[0].message}); fix that first")
    assert isinstance(plan_json, dict)  # the schema admits only an object
    return Plan.from_json(plan_json)


@dataclass(frozen=True)
class MinimalCore:
    """The smallest set of the plan's claims that no valid plan can contain together."""

    claims: tuple[Claim, ...]
    violations: tuple[Violation, ...]  # the checks that rule the set out (unavoidable under it)

    def to_json(self) -> JsonObject:
        return {"core": [c.label for c in self.claims], "atoms": [str(c.atom) for c in self.claims],
                "violations": [as_object(v.to_json()) for v in self.violations]}


class Diagnoser:
    """Minimal cores, nearest fixes and 'why not' answers over one RuleSet."""

    def __init__(self, rules: RuleSet | None = None, onto: Ontology | None = None) -> None:
        self.rules = rules or RuleSet.load()
        self.onto = onto or Ontology.load()
        self.verifier = Verifier(self.rules, self.onto)

    def _statements(self, facts: FactSet) -> tuple[ast.AST, ...]:
        return facts.statements + vocabulary_program(self.onto)

    def minimal_core(self, facts: FactSet, plan_json: object) -> MinimalCore | None:
        """None when the plan (typed, or parsed JSON) is valid; else a subset-minimal core
        (deletion-based shrinking)."""
        plan = _typed(plan_json)
        g = self.rules.control("relaxed", self._statements(facts), _claimed(plan))
        g.ground([("base", [])])
        g.ctl.assign_external(clingo.Function("relaxed"), False)
        claims = claims_of(plan)

        def unsat(subset: list[Claim]) -> list[Claim] | None:
            core = g.core([(c.atom, True) for c in subset])
            if core is None:
                return None
            atoms = g.ctl.symbolic_atoms
            by_literal = {sym.literal: c for c in subset if (sym := atoms[c.atom]) is not None}
            found = [by_literal[x] for x in core if x in by_literal]
            return found or subset

        core = unsat(list(claims))
        if core is None:
            return None
        # A claim that is inconsistent on its own is a smallest core; look for one first.
        for claim in claims:
            if unsat([claim]) is not None:
                return MinimalCore((claim,), self._unavoidable(g, facts, [claim]))
        k = 0
        while k < len(core):
            trial = core[:k] + core[k + 1 :]
            smaller = unsat(trial)
            if smaller is not None:
                core = [c for c in trial if c in smaller] or trial
            else:
                k += 1
        return MinimalCore(tuple(core), self._unavoidable(g, facts, core))

    def _unavoidable(self, g: Grounded, facts: FactSet, core: list[Claim]) -> tuple[Violation, ...]:
        """The checks that no plan with these claims escapes (the fewest errors, relax.lp)."""
        g.ctl.assign_external(clingo.Function("relaxed"), True)
        models = g.models(assumptions=[(c.atom, True) for c in core], optimal_only=True)
        g.ctl.assign_external(clingo.Function("relaxed"), False)
        if not models:
            return ()
        shown, _ = models[-1]
        return self.verifier.check_plan(facts, plan_from_symbols(shown)).errors

    def nearest_fix(self, facts: FactSet, plan_json: object) -> JsonObject:
        """The valid plan with the smallest weighted edit from the candidate (typed, or parsed
        JSON) (fix.lp), as JSON: ``fix`` (the plan), ``cost`` and the ``diff`` to show."""
        plan = _typed(plan_json)
        g = self.rules.control("fix", self._statements(facts), _claimed(plan) + _orig(plan))
        g.ground([("base", [])])
        models = g.models(optimal_only=True)
        if not models:
            raise InputError("plan", "no valid plan exists for these FACTs and rules")
        shown, cost = models[-1]
        fix = plan_from_symbols(shown).to_json()
        for old, new in zip(plan.actions, fix["actions"], strict=False):
            same = (old.primitive, old.arm, old.object_id) == (new["primitive"], new["arm"], new["object_id"])
            if same and old.displacement_m is None:
                new.pop("displacement", None)  # keep the candidate's own omission of the default
        return {"fix": as_object(fix), "cost": cost[0] if cost else 0, "diff": diff(plan.to_json(), fix)}

    def why(self, facts: FactSet, task: str, target: int | None,
            feasibility: FeasibilityCallback | None = None) -> WhyAnswer:
        """See :func:`agrilogic.why.why`."""
        return why(self, facts, task, target, feasibility)


def _orig(plan: Plan) -> str:
    lines = []
    for sym in plan.candidate_atoms():
        name = sym.name.replace("cand_", "orig_", 1)
        if name == "orig_target" or sym.name != "cand_target":
            lines.append(str(clingo.Function(name, sym.arguments)) + ".")
        else:
            lines.append(str(sym) + ".")
    if plan.target_id is None:
        lines.append("orig_no_target.")
    return "\n".join(lines) + "\n"


def diff(old: Mapping[str, Any], new: Mapping[str, Any]) -> list[JsonValue]:
    """Field-by-field changes from one plan to another (for display)."""
    out: list[JsonValue] = []
    for key in ("task", "target_id", "cooperation"):
        if old.get(key) != new.get(key):
            out.append({"field": key, "from": old.get(key), "to": new.get(key)})
    a_old, a_new = old.get("actions", []), new.get("actions", [])
    for k in range(max(len(a_old), len(a_new))):
        x = a_old[k] if k < len(a_old) else None
        y = a_new[k] if k < len(a_new) else None
        if x != y:
            out.append({"field": f"actions[{k}]", "from": x, "to": y})
    for part in ("attributes", "relations"):
        before = {tuple(e) for e in (old.get("evidence") or {}).get(part, [])}
        after = {tuple(e) for e in (new.get("evidence") or {}).get(part, [])}
        for e in sorted(before - after, key=str):
            out.append({"field": f"evidence.{part}", "from": list(e), "to": None})
        for e in sorted(after - before, key=str):
            out.append({"field": f"evidence.{part}", "from": None, "to": list(e)})
    return out
