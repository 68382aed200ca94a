"""One campaign record built as one typed value (:class:`RecordParts`) and written once.

:func:`agrilogic.eval.trial.run.run_trial` gathers a planner's blocks, each typed by the module
that makes it (the plan :class:`~agrilogic.plan.PlanJson`, violations
:class:`~agrilogic.violation.ViolationJson`, the gates :class:`~agrilogic.gates.GateReportJson`,
the confidence check :class:`~agrilogic.confidence.ConfidenceJson`, attempts and failure
(agrilogic/eval/trial/planning.py), feasibility and flags (decide.py), the execution
(execution.py)), into a :class:`RecordParts`; :meth:`RecordParts.to_json` writes the record as the
:class:`~agrilogic.eval.records.trial_json.TrialJson` the campaign schema-checks and appends, keys in
the order the campaign's records have always had. The blocks built here are the
trial's ``config`` (:func:`config_json`), ``reference`` (:func:`reference_json`) and
``occlusion_evidence`` (:func:`evidence_json`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from agrilogic.confidence import ConfidenceOutcome
from agrilogic.eval.records.log import occluded_by_flexible
from agrilogic.eval.records.trial_json import (
    BaselineJson,
    ConfigJson,
    EvidenceJson,
    ExecutionJson,
    FactsJson,
    FeasibilityJson,
    FlagsJson,
    RecordBlocksJson,
    RecordHeadJson,
    RecordTimingJson,
    ReferenceJson,
    SceneJson,
    SecondViewBlockJson,
    TimingJson,
    TrialJson,
)
from agrilogic.eval.trial.planning import Decision
from agrilogic.eval.trial.spec import SCHEMA_VERSION, PlannerSpec, TrialConfig, TrialSpec, trial_id
from agrilogic.plan import PlanJson
from agrilogic.sim.robot_plan import Arms
from agrilogic.solver.ruleset import RuleSet


@dataclass(frozen=True)
class RecordParts:
    """One planner's record on one trial, block by block (``trial.schema.json``).

    Attributes:
        decision: the planner's attempts, failure and ``planner_extra``.
        plan: the released plan as the record keeps it (None: no plan, or withheld for a re-observe).
        confidence: the confidence check (None with ``--confidence off``).
        second_view: the second view the plan was made on (None: none was taken for it).
    """

    spec: TrialSpec
    label: str
    config: ConfigJson
    scene: SceneJson
    facts: FactsJson
    reference: ReferenceJson
    decision: Decision
    plan: PlanJson | None
    feasibility: FeasibilityJson
    execution: ExecutionJson
    flags: FlagsJson
    baseline: BaselineJson
    confidence: ConfidenceOutcome | None
    second_view: SecondViewBlockJson | None
    occlusion_evidence: EvidenceJson | None
    timing: TimingJson

    def to_json(self) -> TrialJson:
        """The record, written once (the optional blocks only when there is one)."""
        decision = self.decision
        head: RecordHeadJson = {
            "schema_version": SCHEMA_VERSION,
            "trial_id": trial_id(self.spec.pair_id, self.label),
            "seed": int(self.spec.seed),
            "config": self.config,
            "scene": self.scene,
            "facts": self.facts,
            "reference": self.reference,
            "attempts": decision.attempts_json(),
            "plan": self.plan,
            "failure": None if decision.failure is None else decision.failure.to_json(),
            "feasibility": self.feasibility,
            "execution": self.execution,
            "flags": self.flags,
            "baseline": self.baseline,
            "planner_extra": dict(decision.extra),
        }
        blocks: RecordBlocksJson = {}
        if self.confidence is not None:
            blocks["confidence"] = self.confidence.to_json()
        if self.second_view is not None:
            blocks["second_view"] = self.second_view
        if self.occlusion_evidence is not None:
            blocks["occlusion_evidence"] = self.occlusion_evidence
        timing: RecordTimingJson = {"timing": self.timing}
        return {**head, **blocks, **timing}


def config_json(pspec: PlannerSpec, cfg: TrialConfig, spec: TrialSpec, arms: Arms | None, variant: int) -> ConfigJson:
    """``config``: the planner and the trial options the record ran under (``variant``: the canopy drawn)."""
    planner = pspec.to_json()
    out: ConfigJson = {
        "planner": planner["planner"], "label": planner["label"], "decoding": planner["decoding"],
        "llm": planner["llm"], "perception": cfg.perception, "mix": cfg.mix,
        "scenario": spec.scenario, "pair": spec.pair_id, "index": spec.index,
        "max_repairs": int(pspec.llm.get("max_repairs", 3)) if pspec.name == "llm" else 0,
        "gates": cfg.gates, "constants": dict(c.split("=", 1) for c in cfg.constants if "=" in c),
        "arms": cfg.arms, "robot": arms.label if arms is not None else None,
        "robot_path": cfg.robot, "rules": list(cfg.rules),
        "width": cfg.width, "height": cfg.height, "execute": cfg.execute,
        "confidence": cfg.confidence, "push_direction": cfg.push_direction,
        "loop": cfg.loop, "max_pushes": cfg.max_pushes}
    if cfg.at_max_pushes != "stop":
        out["at_max_pushes"] = cfg.at_max_pushes
    if cfg.aim != "none":
        out["aim"] = cfg.aim
    if cfg.cart != "reach":
        out["cart"] = cfg.cart
    if cfg.pixel_objects is not None:
        out["pixel_objects"] = cfg.pixel_objects
    out["tool_tilts_deg"] = None if arms is None else list(arms.gate.config.tool_tilts_deg)
    out["variant"] = variant
    return out


def reference_json(labels: Mapping[str, Any]) -> ReferenceJson:
    """``reference``: the rule sheet's labels of the scene (agrilogic/sim/labels.py)."""
    target = labels.get("target_id")
    return {"task": str(labels["task"]), "cooperation": bool(labels["cooperation"]),
            "target_id": None if target is None else int(target), "rule": str(labels.get("rule", "")),
            # the cooperation label (agrilogic/sim/labels.py): "access" (the approach alone has no
            # access), with the older "occlusion" reading beside it; records without it: "occlusion"
            "cooperation_rule": str(labels.get("cooperation_rule", "occlusion")),
            "cooperation_occlusion": bool(labels.get("cooperation_occlusion", labels["cooperation"])),
            "approach_access": labels.get("approach_access"),
            "matches_scenario": bool(labels.get("matches_scenario", True)),
            # Section 4.2 feasibility (agrilogic/sim/labels.py): did the reference plan pass
            # the motion gate, after how many ranked candidates and canopy re-draws
            "feasible": labels.get("reference_feasible"),
            "candidates_tried": int(labels.get("candidates_tried", 0)),
            "redraws": int(labels.get("redraws", 0)),
            "redraws_infeasible": int(labels.get("redraws_infeasible", 0)),
            # cart placement (agrilogic/sim/placement.py): the kept stop (null = the default)
            # and how many stops were tried over all variants
            "placement": labels.get("placement"),
            "placements_tried": int(labels.get("placements_tried", 0)),
            # how the gate ranks the reference plan's push (motion/clearing.py clearance_tier; null: no push)
            "push_tier": labels.get("reference_push_tier"),
            # every canopy variant drawn: why it was not kept ("" = kept) and the cart stops
            # tried for it, each with why it was not kept (agrilogic/eval/trial/observe.py)
            "draws": list(labels.get("draws", []))}


def evidence_json(target: int | None, gt_atoms: Sequence[str], admitted_atoms: Sequence[str],
                  rules: RuleSet) -> EvidenceJson | None:
    """``occlusion_evidence``: is an ``occluded`` FACT with a flexible occluder on ``target`` in the
    ground-truth and the admitted FACTs (None: no target)."""
    if target is None:
        return None
    return {"ground_truth": occluded_by_flexible(gt_atoms, int(target), rules),
            "admitted": occluded_by_flexible(admitted_atoms, int(target), rules)}


__all__ = ["RecordParts", "config_json", "evidence_json", "reference_json"]
