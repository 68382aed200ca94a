"""The CLI's text form of a planner's result, a verdict, a minimal core and a nearest fix.

Each function reads typed values (:class:`~agrilogic.planners.base.PlannerResult`,
:class:`~agrilogic.verify.CheckResult`, :class:`~agrilogic.diagnose.MinimalCore`) and returns
the lines ``agrilogic plan`` / ``check`` / ``explain`` print without ``--json``.
"""

from __future__ import annotations

import json
from typing import Any

from agrilogic.diagnose import MinimalCore
from agrilogic.planners.base import (
    OUTCOME_REOBSERVE,
    LanguageModelExtras,
    PlannerResult,
    RuleExtras,
    SolverExtras,
)
from agrilogic.verify import CheckResult


def _target(target_id: int | None) -> str:
    """A decision's target as the text prints it: ``-`` for a decision without one (idle)."""
    return "-" if target_id is None else str(target_id)


def plan_text(result: PlannerResult) -> str:
    """``agrilogic plan``: the decision, its actions, the verdict, and what the planner adds."""
    lines = [f"planner: {result.planner}"]
    plan = result.plan
    if plan is None and result.outcome == OUTCOME_REOBSERVE:
        lines.append("outcome: RE-OBSERVE: the decision rests on uncertain FACTs: "
                     + ", ".join(result.withheld.uncertain_facts if result.withheld else ()))
    elif plan is None:
        lines.append(f"no plan: {result.failure or 'planning failed'}")
    else:
        lines.append(f"decision: {plan.task} target {_target(plan.target_id)}, "
                     f"cooperation {'yes' if plan.cooperation else 'no'}")
        for k, a in enumerate(plan.actions, start=1):
            disp = f"  ({a.displacement_m:.3f} m)" if a.displacement_m is not None else ""
            lines.append(f"  {k}. {a.primitive:<9}{a.arm:<10} object {a.object_id}{disp}")
    if result.verification is not None:
        lines.append(verdict_line(result.verification))
        lines.extend(f"  [{v.severity}] {v.code}: {v.message}" for v in result.verification.violations)
    extras = result.extras
    if isinstance(extras, SolverExtras):
        lines.extend(_solver_lines(extras))
    if isinstance(extras, LanguageModelExtras) and not result.accepted:
        lines.extend(attempt_lines(result))
    if isinstance(extras, RuleExtras):
        trace = extras.trace
        lines.append(f"trace (Algorithm 1): task {trace.task}, V* = {list(trace.targets)}, "
                     f"V_rig = {list(trace.rigid_occluders)}, V_flex = {list(trace.flexible_occluders)}, "
                     f"c = {int(trace.cooperation)}")
    return "\n".join(lines) + "\n"


def _solver_lines(extras: SolverExtras) -> list[str]:
    """The solver planner's cost vector, its alternatives and what made it re-plan."""
    lines = []
    if extras.cost is not None:
        priorities = " > ".join(extras.preferences)
        lines.append(f"optimisation cost (priority {priorities}): {list(extras.cost)}")
    for k, alt in enumerate(extras.alternatives, start=1):
        p = alt.plan
        acts = ", ".join(f"{a.primitive} {a.object_id}" for a in p.actions) or "no actions"
        lines.append(f"  alternative {k}: {p.task} target {_target(p.target_id)} ({acts}), cost {list(alt.cost)}")
    for r in extras.replans:
        lines.append(f"  re-planned after: {'; '.join(v.message for v in r.violations)}")
    return lines


def attempt_lines(result: PlannerResult) -> list[str]:
    """A failed language-model decision: each attempt's first problem (what its repair was told first)."""
    lines = []
    attempts = result.extras.attempts if isinstance(result.extras, LanguageModelExtras) else ()
    for k, attempt in enumerate(attempts, start=1):
        record = attempt.to_json()
        errors = [v for v in record.get("violations", []) if v.get("severity") == "error"]
        if record.get("parse_error"):
            first = str(record["parse_error"])
        elif errors:
            v = errors[0]
            more = f" (+{len(errors) - 1} more)" if len(errors) > 1 else ""
            first = f"[{v['category']}/{v['code']}] {v['message']}{more}"
        else:
            first = "accepted" if record.get("accepted") else "rejected without a recorded violation"
        lines.append(f"  attempt {k}: {first}")
    return lines


def verdict_line(check: CheckResult) -> str:
    """One line: valid or INVALID, the error and warning counts, and whether it hallucinated."""
    n_err = len(check.errors)
    return (f"verification: {'valid' if check.valid else 'INVALID'} "
            f"({n_err} errors, {len(check.violations) - n_err} warnings)"
            + (", hallucination" if check.hallucination else ""))


def core_text(core: MinimalCore | None, schema_invalid: bool) -> str:
    """``explain --minimal``: the claims that cannot hold together, and the checks that rule them out."""
    if schema_invalid:
        return "minimal core: the plan fails its JSON Schema; fix the schema violations first\n"
    if core is None:
        return "minimal core: none (the plan's claims hold together)\n"
    lines = ["minimal core: these claims cannot hold together with the FACTs and rules:"]
    lines += [f"  - {c.label}" for c in core.claims]
    lines.append("  ruled out by:")
    lines += [f"    {v.code}: {v.message} ({v.rule})" for v in core.violations]
    return "\n".join(lines) + "\n"


def fix_text(fix: dict[str, Any] | None) -> str:
    """``explain --fix``: the nearest valid plan as a field-by-field diff."""
    if fix is None:
        return "nearest valid plan: the plan fails its JSON Schema; fix that first\n"
    if not fix["diff"]:
        return "nearest valid plan: the plan itself (edit cost 0)\n"
    lines = [f"nearest valid plan (edit cost {fix['cost']}):"]
    for d in fix["diff"]:
        lines.append(f"  {d['field']}: {json.dumps(d['from'])} -> {json.dumps(d['to'])}")
    return "\n".join(lines) + "\n"
