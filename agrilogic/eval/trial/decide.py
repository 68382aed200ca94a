"""One planner's decision on one trial's admitted FACTs: plan, verify/repair, feasibility
screening, the Table 4 flags and the confidence check (:func:`decide`).

:func:`agrilogic.eval.trial.run.run_trial` calls it once per planner on the first view, and again
on the fused scene when a second view was taken (:mod:`agrilogic.eval.trial.second_view`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from agrilogic.confidence import ConfidenceOutcome, assess, planner_group
from agrilogic.errors import InputError
from agrilogic.eval.trial.motion_check import Screening
from agrilogic.eval.trial.planning import Decision, errors_of, plan_asp, plan_llm, plan_rules, violation_json
from agrilogic.eval.trial.resources import Modules
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig


@dataclass(frozen=True)
class Decided:
    """A planner's decision and what was checked about it.

    Attributes:
        screening: the motion-gate screening (its verdicts are reused by the execution).
        decision: the planner's attempts, accepted plan or failure.
        feasibility: the record's ``feasibility`` block.
        flags: PSR, FnE, CAS and the hallucination flag of the final candidate.
        confidence: the confidence check (None when ``--confidence off``).
    """

    screening: Screening
    decision: Decision
    feasibility: dict[str, Any]
    flags: dict[str, bool]
    confidence: ConfidenceOutcome | None

    @property
    def plan(self) -> dict[str, Any] | None:
        return self.decision.plan


def validity_flags(final: Any, hallucination: bool) -> dict[str, bool]:
    """PSR, FnE, CAS of the final candidate, and the trial-level hallucination flag."""
    if final is None or final.plan is None:
        return {"psr": False, "fne": False, "cas": False, "hallucination": bool(hallucination)}
    schema_ok = not errors_of(final, "schema")
    return {"psr": schema_ok and not errors_of(final, "precondition"),
            "fne": schema_ok and not errors_of(final, "feasibility"),
            "cas": schema_ok and not errors_of(final, "sequence"),
            "hallucination": bool(hallucination or final.hallucination)}


def decide(pspec: PlannerSpec, cfg: TrialConfig, seed: int, admitted: Any, scene_json: Mapping[str, Any],
           rules: Any, verifier: Any, exec_config: Any, arms: Any | None, modules: Modules) -> Decided:
    """Plan with ``pspec`` on ``admitted`` (``scene_json``: the geometry the gate screens on)."""
    gate = dataclasses.replace(arms.gate, seed=seed) if arms is not None else None
    screening = Screening(gate, scene_json, exec_config)
    if pspec.name == "rules":
        decision = plan_rules(admitted, rules, verifier, screening, modules)
    elif pspec.name == "asp":
        decision = plan_asp(admitted, rules, verifier, screening, scene_json, modules,
                            planner_group(cfg.confidence, "asp"))
    elif pspec.name == "llm":
        decision = plan_llm(admitted, verifier, pspec, seed, screening, scene_json, modules)
    else:
        raise InputError("--planner", f"unknown planner {pspec.name!r}")
    plan = decision.plan
    feasibility: dict[str, Any] = {"checked": False, "feasible": None, "steps": [], "violations": []}
    if plan is not None:
        found = screening.violations(plan)
        feasibility = {"checked": True, "feasible": not any(v.is_error for v in found),
                       "steps": screening.steps(plan), "violations": [violation_json(v) for v in found],
                       "screener": "robot" if screening.gate is not None else "proxy"}
    flags = validity_flags(decision.final, decision.hallucination)
    candidate = decision.attempts[-1]["parse"]["plan"] if decision.attempts else None
    if plan is None and candidate is not None and flags["fne"]:
        # the logic gate stopped this candidate before the motion layer saw it: screen it
        # now, so FnE says whether it was executable rather than that nobody looked
        flags["fne"] = not any(v.is_error for v in screening.violations(candidate))
    if screening.calls:
        modules.add("feasibility", screening.seconds, calls=screening.calls)
    conf = None
    if cfg.confidence != "off":
        with modules.timed("confidence"):
            typed = decision.final.plan if plan is not None else None  # the verifier's typed plan
            conf = assess(cfg.confidence, pspec.name, rules, admitted, typed, feasibility["feasible"] is True, plan)
    return Decided(screening, decision, feasibility, flags, conf)


__all__ = ["Decided", "decide", "validity_flags"]
