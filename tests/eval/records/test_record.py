"""TrialRecord: its indicators, the consistency checks it is built with, and its immutability."""

from __future__ import annotations

import dataclasses

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.records.record import TrialRecord


def rec(**over: object) -> TrialRecord:
    base: dict[str, object] = dict(
        trial_id="x", task_ref="harvest", task_pred="harvest", coop_ref=True, coop_pred=True,
        target_ref="3", target_pred="3", psr=True, fne=True, cas=True, hallucination=False,
        executed=True, success=True, safety_risk=False, abort_reason=None, exec_time_s=8.0)
    base.update(over)
    return TrialRecord(**base)  # type: ignore[arg-type]


def test_indicators() -> None:
    t = rec()
    assert t.decision_agrees and t.valid_plan and t.valid_strict and t.successful_and_safe
    assert not rec(hallucination=True).valid_strict and rec(hallucination=True).valid_plan
    assert not rec(fne=False).valid_plan
    assert not rec(target_pred="4").decision_agrees and rec(target_pred="4").task_agrees
    assert not rec(safety_risk=True).successful_and_safe
    failed = rec(task_pred=None, coop_pred=None, target_pred=None, executed=False, success=False,
                 abort_reason="invalid_plan", exec_time_s=None, coop_ref=False)
    assert not failed.task_agrees and not failed.target_agrees
    assert failed.coop_agrees  # no plan plans no cooperation, as the reference asks
    assert failed.logically_invalid and not rec().logically_invalid
    assert rec(psr=False, executed=True).logically_invalid  # an invalid plan that got executed


def test_same_action_uses_the_logged_baseline_else_the_reference() -> None:
    assert rec().same_action_as_rule
    assert rec(coop_pred=False).same_action_as_rule  # cooperation is not part of the action
    assert not rec(target_pred="4").same_action_as_rule
    assert not rec(rule_task="harvest", rule_coop=True, rule_target="9").same_action_as_rule


@pytest.mark.parametrize("over, field", [
    (dict(success=True, executed=False, abort_reason="infeasible"), "success"),
    (dict(executed=False, success=False, abort_reason=None), "abort_reason"),
    (dict(abort_reason="invalid_plan", success=False), "abort_reason"),
    (dict(task_pred=None, coop_pred=None, executed=False, success=False, abort_reason="invalid_plan"),
     "target_pred"),
    (dict(coop_pred=None), "coop_pred"),
    (dict(exec_time_s=float("nan")), "exec_time_s"),
    (dict(safety_risk=True, executed=False, success=False, abort_reason="infeasible"), "safety_risk"),
])
def test_contradictory_records_are_refused(over: dict[str, object], field: str) -> None:
    with pytest.raises(InputError, match=f"trial 'x': {field}"):
        rec(**over)


def test_records_are_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        rec().psr = False  # type: ignore[misc]


REOBSERVED = dict(task_pred=None, coop_pred=None, target_pred=None, executed=False, success=False,
                  exec_time_s=None, reobserve=True)


def test_a_reobserve_decision_is_neither_executed_nor_aborted() -> None:
    t = rec(**REOBSERVED)
    assert t.reobserve is True and not t.planned and not t.decision_agrees and t.abort_reason is None
    assert rec().reobserve is None  # confidence off: not recorded at all


@pytest.mark.parametrize("over, field", [
    (dict(REOBSERVED, executed=True), "reobserve"),
    (dict(REOBSERVED, abort_reason="invalid_plan"), "reobserve"),
    (dict(REOBSERVED, task_pred="harvest", coop_pred=True, target_pred="3"), "reobserve"),
    (dict(REOBSERVED, execution_skipped=True), "reobserve"),
])
def test_contradictory_reobserve_records_are_refused(over: dict[str, object], field: str) -> None:
    with pytest.raises(InputError, match=f"trial 'x': {field}"):
        rec(**over)
