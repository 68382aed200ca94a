"""Table 8 (task-stratified), Table 11 (outcome partition) and Table 10 (rule baseline) by hand."""

from __future__ import annotations

from agrilogic.eval.metrics import breakdown
from agrilogic.eval.metrics.rate import Rate
from agrilogic.eval.records.record import TrialRecord


def rec(tid: str, task: str, **over: object) -> TrialRecord:
    base: dict[str, object] = dict(
        trial_id=tid, task_ref=task, task_pred=task, coop_ref=False, coop_pred=False, target_ref="3",
        target_pred="3", psr=True, fne=True, cas=True, hallucination=False, executed=True, success=True,
        safety_risk=False, abort_reason=None, exec_time_s=None)
    base.update(over)
    return TrialRecord(**base)  # type: ignore[arg-type]


TRIALS = (
    rec("1", "thin"),
    rec("2", "thin", target_pred="4", safety_risk=True),
    rec("3", "harvest", hallucination=True, executed=False, success=False, abort_reason="invalid_plan"),
    rec("4", "harvest", coop_pred=True, success=False),  # executed, failed, no abort
    rec("5", "idle", task_pred="thin", target_ref=None, psr=False, executed=False, success=False,
        abort_reason="infeasible"),
)


def test_by_task_in_table_order_then_overall() -> None:
    rows = breakdown.by_task(TRIALS)
    assert [r.task for r in rows] == ["harvest", "thin", "idle", "overall"]
    harvest, thin, idle, overall = rows
    assert harvest.n == 2 and harvest.rates["hr"] == Rate(1, 2) and harvest.rates["cda"] == Rate(1, 2)
    assert thin.rates["tsa"] == Rate(1, 2) and thin.rates["asr"] == Rate(2, 2) and thin.rates["ss"] == Rate(1, 2)
    assert idle.rates["tpa"] == Rate(0, 1) and idle.rates["tsa"] == Rate(0, 1)
    assert overall.n == 5 and overall.rates["asr"] == Rate(2, 5)


def test_outcomes_partition_the_trials() -> None:
    out = breakdown.outcomes(TRIALS)
    assert [k for k, _ in breakdown.OUTCOMES] == list(out)
    assert {k: v.numerator for k, v in out.items()} == {
        "successful_safe": 1, "successful_risk": 1, "executed_failed": 1, "aborted_invalid_plan": 1,
        "aborted_infeasible": 1, "re_observe": 0, "not_executed": 0}
    assert sum(v.numerator for v in out.values()) == len(TRIALS)


def test_rule_comparison_with_the_reference_standing_in() -> None:
    rc = breakdown.rule_comparison(TRIALS)
    assert not rc.baseline_logged
    assert rc.same == Rate(3, 5)  # 2 (other target) and 5 (other task) differ
    assert rc.same_asr == Rate(1, 3) and rc.same_ss == Rate(1, 3) and rc.same_cda == Rate(2, 3)
    assert rc.different_valid_plan == Rate(1, 2) and rc.different_valid_strict == Rate(1, 2)


def test_rule_comparison_with_a_logged_baseline() -> None:
    trials = [rec("1", "thin", rule_task="thin", rule_coop=False, rule_target="4", target_pred="4")]
    rc = breakdown.rule_comparison(trials)
    assert rc.baseline_logged and rc.same == Rate(1, 1)  # agrees with the rule, not with the reference
