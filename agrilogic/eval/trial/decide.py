"""One planner's decision on one trial's admitted FACTs: plan, verify/repair, feasibility
screening, the Table 4 flags and the confidence check (:func:`decide`).

:func:`agrilogic.eval.trial.run.run_trial` calls it once per planner on the first view, and again
on the fused scene when a second view was taken (:mod:`agrilogic.eval.trial.second_view`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from agrilogic.confidence import ConfidenceOutcome, assess
from agrilogic.eval.records.trial_json import FeasibilityJson, FlagsJson
from agrilogic.eval.trial.motion_check import Screening
from agrilogic.eval.trial.planning import Decision, errors_of, plan_trial, violation_json
from agrilogic.eval.trial.resources import Modules
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig
from agrilogic.facts import FactSet
from agrilogic.plan import Plan, PlanJson
from agrilogic.planners.base import BaselineTrace
from agrilogic.scene import Scene
from agrilogic.sim.outcome import ExecConfig
from agrilogic.sim.robot_plan import Arms
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import CheckResult, Verifier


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
    feasibility: FeasibilityJson
    flags: FlagsJson
    confidence: ConfidenceOutcome | None

    @property
    def plan(self) -> Plan | None:
        return self.decision.plan

    @property
    def plan_json(self) -> PlanJson | None:
        """The accepted plan as the trial record keeps it (the language model's own JSON)."""
        return self.decision.plan_json


def validity_flags(final: CheckResult | None, hallucination: bool) -> FlagsJson:
    """PSR, FnE, CAS of the final candidate, and the trial-level hallucination flag."""
    if final is None or final.plan is None:
        return {"psr": False, "fne": False, "cas": False, "hallucination": bool(hallucination)}
    schema_ok = not errors_of(final, "schema")
    return {"psr": schema_ok and not errors_of(final, "precondition"),
            "fne": schema_ok and not errors_of(final, "feasibility"),
            "cas": schema_ok and not errors_of(final, "sequence"),
            "hallucination": bool(hallucination or final.hallucination)}


def decide(pspec: PlannerSpec, cfg: TrialConfig, seed: int, admitted: FactSet, scene: Scene,
           rules: RuleSet, verifier: Verifier, exec_config: ExecConfig, arms: Arms | None, modules: Modules,
           baseline: tuple[BaselineTrace, Plan] | None = None) -> Decided:
    """Plan with ``pspec`` on ``admitted`` (``scene``: the scene it was admitted from, which the gate screens);
    ``baseline``: Algorithm 1's decision on ``admitted``, already solved (the rule planner reuses it)."""
    gate = dataclasses.replace(arms.gate, seed=seed) if arms is not None else None
    screening = Screening(gate, scene, exec_config)
    decision = plan_trial(pspec, cfg.confidence, seed, admitted, rules, verifier, screening, modules, baseline)
    plan = decision.plan
    feasibility: FeasibilityJson = {"checked": False, "feasible": None, "steps": [], "violations": []}
    if plan is not None:
        found = screening.violations(plan)
        feasibility = {"checked": True, "feasible": not any(v.is_error for v in found),
                       "steps": screening.steps(plan), "violations": [violation_json(v) for v in found],
                       "screener": "robot" if screening.gate is not None else "proxy"}
    flags = validity_flags(decision.final, decision.hallucination)
    last = decision.attempts[-1] if decision.attempts else None
    candidate = last.check.plan if last is not None and last.stored_plan is not None and last.check else None
    if plan is None and candidate is not None and flags["fne"]:
        # the logic gate stopped this candidate before the motion layer saw it: screen it
        # now, so FnE says whether it was executable rather than that nobody looked
        flags["fne"] = not any(v.is_error for v in screening.violations(candidate))
    if screening.calls:
        modules.add("feasibility", screening.seconds, calls=screening.calls)
    conf = None
    if cfg.confidence != "off":
        with modules.timed("confidence"):
            conf = assess(cfg.confidence, pspec.name, rules, admitted, plan, feasibility["feasible"] is True,
                          decision.plan_json)
    return Decided(screening, decision, feasibility, flags, conf)


__all__ = ["Decided", "decide", "validity_flags"]
