"""Explanations for people: each violation with its rule, the FACTs behind it, or the missing one.

Nothing here decides validity: the verdict, the violations, their rule
locations and the support atoms all come from the verifier (asp/verify/).
This module only looks FACTs up and lays the answer out.
"""

from __future__ import annotations

from dataclasses import dataclass

from agrilogic.facts import FactSet
from agrilogic.jsonio import JsonObject, JsonValue, as_object
from agrilogic.solver.check_docs import CheckInfo
from agrilogic.verify import CheckResult, Verifier
from agrilogic.violation import CATEGORIES, Violation


@dataclass(frozen=True)
class ExplainedViolation:
    violation: Violation
    rule_text: str
    missing_fact: str | None  # the unmet FACT, when the check names one that F lacks
    present_fact: str | None  # the FACT that triggered the check, when F holds it
    object_facts: tuple[str, ...]  # everything F says about the objects involved

    def to_json(self) -> JsonObject:
        out = as_object(self.violation.to_json())
        out.update(rule_text=self.rule_text, missing_fact=self.missing_fact,
                   triggering_fact=self.present_fact, object_facts=list(self.object_facts))
        return out


@dataclass(frozen=True)
class Explanation:
    scene_id: str
    result: CheckResult
    items: tuple[ExplainedViolation, ...]

    def to_json(self) -> JsonObject:
        groups: dict[str, list[JsonValue]] = {}
        for item in self.items:
            groups.setdefault(item.violation.category, []).append(item.to_json())
        return {
            "scene_id": self.scene_id,
            "valid": self.result.valid,
            "hallucination": self.result.hallucination,
            "categories": {category: items for category, items in groups.items()},
            "support": [{"claim": c, "fact": f} for c, f in self.result.support],
        }

    def to_text(self) -> str:
        r = self.result
        n_err = sum(v.is_error for v in r.violations)
        n_warn = len(r.violations) - n_err
        verdict = "VALID" if r.valid else "INVALID"
        lines = [f"scene {self.scene_id}: plan is {verdict} ({n_err} errors, {n_warn} warnings)"
                 + ("; hallucination: the plan cites things that are not FACTs" if r.hallucination else "")]
        for cat in CATEGORIES:
            items = [i for i in self.items if i.violation.category == cat]
            if not items:
                continue
            lines.append("")
            lines.append(f"== {cat} ==")
            for item in items:
                v = item.violation
                mark = "error" if v.is_error else "warning"
                lines.append(f"- [{mark}] {v.code}: {v.message}")
                if v.rule:
                    lines.append(f"    rule at {v.rule}:")
                    lines.extend(f"      {line}" for line in item.rule_text.splitlines())
                if item.missing_fact:
                    lines.append(f"    missing FACT: {item.missing_fact}")
                if item.present_fact:
                    lines.append(f"    triggered by FACT: {item.present_fact}")
                if item.object_facts:
                    lines.append(f"    FACTs of the objects involved: {' '.join(item.object_facts)}")
        if r.valid and r.support:
            lines.append("")
            lines.append("the plan rests on these FACTs:")
            for claim, fact in r.support:
                lines.append(f"  {claim:<10} {fact}")
        return "\n".join(lines) + "\n"


def _object_facts(facts: FactSet, ids: tuple[int, ...]) -> tuple[str, ...]:
    out: list[str] = []
    for i in ids:
        o = facts.object(i)
        if o is None:
            out.append(f"(no object {i})")
            continue
        out.append(f"obj({o.id},{o.cls})")
        out.extend(f"attr({o.id},{a})" for a in o.attributes)
    return tuple(out)


def explain(verifier: Verifier, facts: FactSet, plan: object, result: CheckResult | None = None) -> Explanation:
    """Check ``plan`` (unless a result is given) and explain every violation."""
    result = result or verifier.check(facts, plan)
    atoms = set(facts.atoms())
    checks: dict[str, CheckInfo] = dict(verifier.rules.checks("verify"))
    items = []
    for v in result.violations:
        info = checks.get(v.code)
        text = "\n".join(info.rule_texts) if info else ""
        fact_like = v.detail is not None and v.detail.split("(", 1)[0] in ("obj", "attr", "rel")
        missing = v.detail if fact_like and v.detail not in atoms else None
        present = v.detail if fact_like and v.detail in atoms else None
        items.append(ExplainedViolation(v, text, missing, present, _object_facts(facts, v.objects)))
    return Explanation(facts.scene_id, result, tuple(items))
