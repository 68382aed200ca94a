"""One evaluated trial (Section 4.1) as a checked value.

A :class:`TrialRecord` holds exactly what the paper's Section 4 metrics need: the
expert reference decision, the planner's decision, the logical-validity flags of
Table 4 (PSR, FnE, CAS), the trial-level hallucination flag (HR) and the execution
outcome. The per-trial indicators of Eqs. (34)-(38) are properties of the record, so
every metric in :mod:`agrilogic.eval.metrics.section4` is a count over them.

Two sources give records: :func:`agrilogic.eval.records.table.load_table` (the plain CSV
table) and :func:`agrilogic.eval.records.log.load_campaign` (the JSON Lines records a campaign
writes). Either way a record whose fields contradict each other is refused
(:func:`consistency_problem`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from agrilogic.errors import InputError

AbortReason = Literal["invalid_plan", "infeasible"]
ABORT_REASONS: tuple[str, ...] = ("invalid_plan", "infeasible")


class TrialConsistencyError(InputError):
    """A record whose fields contradict each other; ``field`` names the offending one."""

    def __init__(self, where: str, field: str, problem: str) -> None:
        self.field = field
        super().__init__(f"{where}: {field}", problem)


@dataclass(frozen=True)
class TrialRecord:
    """One trial's reference labels, decision, validity flags and outcome.

    Attributes:
        trial_id: unique name of the trial.
        task_ref, coop_ref, target_ref: the expert reference decision d_ref = (tau, c, eta)
            of Eq. (34); ``target_ref`` is None when the reference has no target (idle).
        task_pred, coop_pred, target_pred: the planner's decision d; ``task_pred`` is None
            when planning failed (then ``target_pred`` is None and ``coop_pred`` None or False).
        psr, fne, cas: the logical-validity flags of Table 4.
        hallucination: any generation attempt was evidence-inconsistent (HR, Section 4.2).
        executed: the motion was started on the robot.
        success: the sequence completed and achieved its effect (ASR).
        safety_risk: a safety risk was observed during execution.
        abort_reason: why the trial stopped short: ``invalid_plan`` (the validity gate,
            always before execution) or ``infeasible`` (motion-layer screening); None otherwise.
        exec_time_s: execution time [s]; None when nothing was executed.
        rule_task, rule_coop, rule_target: the paired rule-based baseline's decision
            (Table 10); when ``rule_task`` is None the reference labels stand in for it.
        occluded_fact_gt, occluded_fact_admitted: whether an ``occluded`` FACT with a flexible
            occluder on the decision's target is in the ground-truth / admitted FACT set
            (only campaign records carry these; None otherwise).
        planner: the planner label (``rules``, ``asp``, ``llm-free`` ...); None when not logged.
        execution_skipped: the plan passed screening but was not executed (``--no-execute``);
            then nothing about the execution is known (see :mod:`agrilogic.eval.metrics.measured`).
        reobserve: the decision was ``re-observe`` (``--confidence``: it rested on an uncertain
            critical FACT, so no plan was released); False when confidence-aware planning was
            on and the decision was a plan; None when it was off.
    """

    trial_id: str
    task_ref: str
    task_pred: str | None
    coop_ref: bool
    coop_pred: bool | None
    target_ref: str | None
    target_pred: str | None
    psr: bool
    fne: bool
    cas: bool
    hallucination: bool
    executed: bool
    success: bool
    safety_risk: bool
    abort_reason: AbortReason | None
    exec_time_s: float | None
    rule_task: str | None = None
    rule_coop: bool | None = None
    rule_target: str | None = None
    occluded_fact_gt: bool | None = None
    occluded_fact_admitted: bool | None = None
    planner: str | None = None
    execution_skipped: bool = False
    reobserve: bool | None = None

    def __post_init__(self) -> None:
        problem = consistency_problem(self)
        if problem is not None:
            raise TrialConsistencyError(f"trial {self.trial_id!r}", *problem)

    # -- per-trial indicators --------------------------------------------------------
    @property
    def planned(self) -> bool:
        """A plan came out of the planner (``task_pred`` given)."""
        return self.task_pred is not None

    @property
    def planned_cooperation(self) -> bool:
        """The plan asks for cooperative control (a failed plan asks for none)."""
        return self.coop_pred is True

    @property
    def task_agrees(self) -> bool:
        """TPA indicator: tau_i = tau_i^ref."""
        return self.task_pred == self.task_ref

    @property
    def coop_agrees(self) -> bool:
        """CDA indicator: c_i = c_i^ref."""
        return self.planned_cooperation == self.coop_ref

    @property
    def target_agrees(self) -> bool:
        """TSA indicator: eta_i = eta_i^ref (a failed plan never agrees)."""
        return self.planned and self.target_pred == self.target_ref

    @property
    def decision_agrees(self) -> bool:
        """a_i = 1[d_i = d_i^ref], the full decision tuple (Eq. 34)."""
        return self.task_agrees and self.coop_agrees and self.target_agrees

    @property
    def valid_plan(self) -> bool:
        """v_i^plan = 1[PSR and FnE and CAS] (Eq. 35, first line)."""
        return self.psr and self.fne and self.cas

    @property
    def valid_strict(self) -> bool:
        """v_i = 1[PSR and FnE and CAS and not HR] (Eq. 35, second line)."""
        return self.valid_plan and not self.hallucination

    @property
    def successful_and_safe(self) -> bool:
        """e_i: succeeded with no safety risk observed (Section 4.2, VEC)."""
        return self.success and not self.safety_risk

    @property
    def logically_invalid(self) -> bool:
        """An invalid logical plan (Eq. 33): rejected by the validity gate, or failing PSR or CAS."""
        return self.abort_reason == "invalid_plan" or not (self.psr and self.cas)

    @property
    def rule_decision(self) -> tuple[str, bool, str | None]:
        """The rule-based baseline's (task, cooperation, target); the reference when not logged."""
        if self.rule_task is None:
            return (self.task_ref, self.coop_ref, self.target_ref)
        return (self.rule_task, self.rule_coop is True, self.rule_target)

    @property
    def same_action_as_rule(self) -> bool:
        """Same task on the same target as the rule baseline (Table 10; docs/evaluation.md)."""
        rule_task, _, rule_target = self.rule_decision
        return self.task_pred == rule_task and self.planned and self.target_pred == rule_target


def consistency_problem(r: TrialRecord) -> tuple[str, str] | None:
    """The first contradiction between a record's fields, as (field, message), or None."""
    if r.task_pred is None and r.target_pred is not None:
        return "target_pred", "given although task_pred is empty (planning failed)"
    if r.task_pred is None and r.coop_pred is True:
        return "coop_pred", "true although task_pred is empty (planning failed)"
    if r.task_pred is not None and r.coop_pred is None:
        return "coop_pred", "empty although a plan was made (task_pred given)"
    if r.success and not r.executed:
        return "success", "true although executed is false"
    if r.safety_risk and not r.executed:
        return "safety_risk", "true although executed is false"
    if r.success and r.abort_reason is not None:
        return "abort_reason", f"{r.abort_reason!r} although success is true"
    if r.abort_reason == "invalid_plan" and r.executed:
        return "abort_reason", "'invalid_plan' although executed is true (the validity gate runs first)"
    problem = _withheld_problem(r)
    if problem is not None:
        return problem
    if not r.executed and r.abort_reason is None and not (r.execution_skipped or r.reobserve):
        return "abort_reason", ("empty although executed is false (say why: invalid_plan or infeasible, "
                                "or mark execution_skipped / reobserve)")
    if r.executed and not r.planned:
        return "executed", "true although task_pred is empty (nothing to execute)"
    if r.exec_time_s is not None and not (math.isfinite(r.exec_time_s) and r.exec_time_s >= 0):
        return "exec_time_s", f"must be a finite number >= 0, got {r.exec_time_s!r}"
    if r.abort_reason is not None and r.abort_reason not in ABORT_REASONS:
        return "abort_reason", f"must be empty, invalid_plan or infeasible, got {r.abort_reason!r}"
    return None


def _withheld_problem(r: TrialRecord) -> tuple[str, str] | None:
    """Contradictions of a skipped execution (--no-execute) or a re-observe decision."""
    for field, on in (("execution_skipped", r.execution_skipped), ("reobserve", r.reobserve is True)):
        if not on:
            continue
        if r.executed:
            return field, "true although executed is true"
        if r.abort_reason is not None:
            return field, f"true although the trial was aborted ({r.abort_reason})"
    if r.execution_skipped and r.reobserve:
        return "reobserve", "true although execution_skipped is true (a re-observe releases no plan)"
    if r.execution_skipped and not r.planned:
        return "execution_skipped", "true although task_pred is empty (no plan to execute)"
    if r.reobserve and r.planned:
        return "reobserve", "true although task_pred is given (a re-observe decision releases no plan)"
    return None
