"""The paper's breakdown tables: task-stratified (Table 8), outcomes (Table 11), rule baseline (Table 10).

Execution-based cells are :class:`~agrilogic.eval.metrics.measured.NotMeasured` when the trials were
only screened (``--no-execute``); Table 11 gains a category for such trials and one for
re-observe decisions (``--confidence``), shown only when they occur.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from agrilogic.eval.metrics import section4 as m
from agrilogic.eval.metrics.measured import NotMeasured, execution_reason
from agrilogic.eval.metrics.rate import Rate, Trials, count
from agrilogic.eval.records.record import TrialRecord

#: Task order of the tables (harvesting, leaf-removal/pruning, thinning, then idle).
TASK_ORDER: tuple[str, ...] = ("harvest", "prune", "thin", "idle")
TASK_NAMES: dict[str, str] = {"harvest": "Harvesting", "prune": "Leaf-removal/pruning",
                              "thin": "Thinning", "idle": "Idle"}
#: The columns of Table 8.
STRATIFIED_COLUMNS: tuple[tuple[str, str], ...] = (
    ("tpa", "TPA"), ("cda", "CDA"), ("tsa", "TSA"), ("hr", "HR"), ("asr", "ASR"), ("ss", "Successful+safe"),
)
_STRATIFIED_FNS = {"tpa": m.tpa, "cda": m.cda, "tsa": m.tsa, "hr": m.hr, "asr": m.asr,
                   "ss": m.successful_and_safe}
_EXECUTION_COLUMNS = ("asr", "ss")
Cell = Rate | NotMeasured


@dataclass(frozen=True)
class StratumRow:
    """One row of Table 8: the trials whose reference task is ``task`` (``overall``: all)."""

    task: str
    n: int
    rates: dict[str, Cell]


def tasks_present(trials: Trials) -> tuple[str, ...]:
    """The reference tasks that occur, in table order (unknown ones last, sorted)."""
    present = {t.task_ref for t in trials}
    return tuple(t for t in TASK_ORDER if t in present) + tuple(sorted(present - set(TASK_ORDER)))


def by_task(trials: Trials) -> tuple[StratumRow, ...]:
    """Table 8: TPA, CDA, TSA, HR, ASR and successful-and-safe per reference task, then overall."""
    rows = []
    reason = execution_reason(trials)
    for task in tasks_present(trials) + ("overall",):
        pool = list(trials) if task == "overall" else [t for t in trials if t.task_ref == task]
        rates: dict[str, Cell] = {k: (NotMeasured(reason) if reason and k in _EXECUTION_COLUMNS else fn(pool))
                                  for k, fn in _STRATIFIED_FNS.items()}
        rows.append(StratumRow(task, len(pool), rates))
    return tuple(rows)


# -- Table 11 ------------------------------------------------------------------------
#: Outcome categories (a partition of the trials), in the order of Table 11.
OUTCOMES: tuple[tuple[str, str], ...] = (
    ("successful_safe", "Successful and safe execution"),
    ("successful_risk", "Successful, but safety risk detected"),
    ("executed_failed", "Executed, but failed (no effect, no abort)"),
    ("aborted_invalid_plan", "Aborted due to invalid logical plan"),
    ("aborted_infeasible", "Aborted due to physical infeasibility"),
    ("re_observe", "Re-observe: the decision rests on an uncertain FACT (--confidence)"),
    ("not_executed", "Screened, not executed (--no-execute)"),
)
#: Categories only shown when a trial falls in them (absent from the paper's protocol).
OPTIONAL_OUTCOMES: tuple[str, ...] = ("re_observe", "not_executed")
#: Categories that need an observed execution.
EXECUTED_OUTCOMES: tuple[str, ...] = ("successful_safe", "successful_risk", "executed_failed")


def outcome_of(t: TrialRecord) -> str:
    """The Table 11 category of one trial."""
    if t.reobserve:
        return "re_observe"
    if t.execution_skipped:
        return "not_executed"
    if t.success:
        return "successful_risk" if t.safety_risk else "successful_safe"
    if t.abort_reason == "invalid_plan":
        return "aborted_invalid_plan"
    if t.abort_reason == "infeasible":
        return "aborted_infeasible"
    return "executed_failed"


def outcomes(trials: Trials) -> dict[str, Cell]:
    """Table 11: each outcome category's count over all trials (not measured for the executed
    categories when executions were skipped)."""
    tally = Counter(outcome_of(t) for t in trials)
    reason = execution_reason(trials)
    return {key: NotMeasured(reason) if reason and key in EXECUTED_OUTCOMES else Rate(tally[key], len(trials))
            for key, _ in OUTCOMES}


# -- Table 10 ------------------------------------------------------------------------
@dataclass(frozen=True)
class RuleComparison:
    """Table 10: trials where the planner took the rule baseline's action, and where it did not.

    Attributes:
        same, different: trials with the same / a different action (over all trials).
        same_asr, same_ss: ASR and successful-and-safe among same-action trials.
        same_cda: cooperation agreement among same-action trials.
        different_valid_plan, different_valid_strict: the alternative decisions that stayed
            logically valid (V_plan, V_strict) among different-action trials.
        baseline_logged: the rule baseline's own decision was logged (else the reference
            labels, themselves from the rule sheet, stand in for it).
    """

    same: Rate
    different: Rate
    same_asr: Cell
    same_ss: Cell
    same_cda: Rate
    different_valid_plan: Rate
    different_valid_strict: Rate
    baseline_logged: bool


def rule_comparison(trials: Trials) -> RuleComparison:
    """Table 10, with "same action" = same task on the same target as the rule baseline."""
    def same(t: TrialRecord) -> bool:
        return t.same_action_as_rule

    def diff(t: TrialRecord) -> bool:
        return not t.same_action_as_rule

    reason = execution_reason(trials)
    return RuleComparison(
        same=count(trials, same),
        different=count(trials, diff),
        same_asr=NotMeasured(reason) if reason else count(trials, lambda t: t.success, within=same),
        same_ss=NotMeasured(reason) if reason else count(trials, lambda t: t.successful_and_safe, within=same),
        same_cda=count(trials, lambda t: t.coop_agrees, within=same),
        different_valid_plan=count(trials, lambda t: t.valid_plan, within=diff),
        different_valid_strict=count(trials, lambda t: t.valid_strict, within=diff),
        baseline_logged=any(t.rule_task is not None for t in trials),
    )
