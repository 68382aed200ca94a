"""TrialRecord indicators and the per-trial CSV loader, on good and deliberately broken tables."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from agrilogic.errors import InputError, UnknownTokenError
from agrilogic.eval.trial import COLUMNS, TrialRecord, load_table

FIXTURES = Path(__file__).resolve().parent / "fixtures"
BROKEN = FIXTURES / "broken"


def rec(**over: object) -> TrialRecord:
    base: dict[str, object] = dict(
        trial_id="x", task_ref="harvest", task_pred="harvest", coop_ref=True, coop_pred=True,
        target_ref="3", target_pred="3", psr=True, fne=True, cas=True, hallucination=False,
        executed=True, success=True, safety_risk=False, abort_reason=None, exec_time_s=8.0)
    base.update(over)
    return TrialRecord(**base)  # type: ignore[arg-type]


def test_good_table_reads_every_cell_form() -> None:
    a, b, c, d = load_table(FIXTURES / "good.csv")
    assert (a.trial_id, a.coop_pred, a.exec_time_s, a.abort_reason) == ("a", True, 8.5, None)
    assert (b.coop_ref, b.safety_risk, b.target_pred) == (False, True, "9")  # 1/0 booleans
    assert c.task_pred is None and c.coop_pred is None and c.target_pred is None  # planning failed
    assert c.coop_ref is True  # TRUE, any case
    assert c.abort_reason == "invalid_plan" and c.exec_time_s is None
    assert d.abort_reason == "infeasible" and d.rule_decision == ("prune", False, "6")
    assert b.rule_decision == ("thin", False, "9")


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


@pytest.mark.parametrize("name, where, says", [
    ("bad_bool.csv", "bad_bool.csv:3:psr", "expected a boolean (true/false or 1/0), got 'yes'"),
    ("bad_task.csv", "bad_task.csv:2:task_pred", "unknown task 'pick'"),
    ("missing_column.csv", "missing_column.csv:1", "missing column(s) hallucination"),
    ("short_row.csv", "short_row.csv:2", "15 cells, expected 16"),
    ("duplicate_id.csv", "duplicate_id.csv:3:trial_id", "duplicate trial id 'a' (first on line 2)"),
    ("contradictory.csv", "contradictory.csv:2:success", "true although executed is false"),
    ("bad_abort.csv", "bad_abort.csv:2:abort_reason", "expected empty, invalid_plan or infeasible"),
    ("bad_time.csv", "bad_time.csv:2:exec_time_s", "expected a finite time >= 0 s"),
    ("no_abort_reason.csv", "no_abort_reason.csv:2:abort_reason", "empty although executed is false"),
    ("header_only.csv", "header_only.csv:2", "no trials"),
    ("empty.csv", "empty.csv:1", "empty file"),
])
def test_broken_tables_name_file_line_and_column(name: str, where: str, says: str) -> None:
    with pytest.raises(InputError) as info:
        load_table(BROKEN / name)
    message = info.value.one_line()
    assert message.startswith(str(BROKEN / where) + ": "), message
    assert says in message
    assert "\n" not in str(info.value)


def test_unknown_task_lists_the_vocabulary() -> None:
    with pytest.raises(UnknownTokenError) as info:
        load_table(BROKEN / "bad_task.csv")
    assert info.value.vocabulary == ("harvest", "prune", "thin", "idle")


def test_missing_file_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot read the table"):
        load_table(tmp_path / "nope.csv")


def test_columns_are_the_documented_ones() -> None:
    assert ",".join(COLUMNS) == ("trial_id,task_ref,task_pred,coop_ref,coop_pred,target_ref,target_pred,psr,fne,"
                                 "cas,hallucination,executed,success,safety_risk,abort_reason,exec_time_s")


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


def test_optional_columns_label_skip_and_reobserve(tmp_path: Path) -> None:
    head = ",".join((*COLUMNS, "planner", "execution_skipped", "reobserve"))
    rows = ["a,harvest,harvest,true,true,3,3,1,1,1,0,0,0,0,,,rules,1,0",
            "b,harvest,,true,,3,,1,1,1,0,0,0,0,,,asp,0,1",
            "c,thin,thin,false,false,4,4,1,1,1,0,1,1,0,,2.0,asp,,"]
    table = tmp_path / "t.csv"
    table.write_text("\n".join([head, *rows]) + "\n", encoding="utf-8")
    a, b, c = load_table(table)
    assert (a.planner, a.execution_skipped, a.reobserve) == ("rules", True, False)
    assert (b.planner, b.execution_skipped, b.reobserve) == ("asp", False, True)
    assert (c.planner, c.execution_skipped, c.reobserve) == ("asp", False, None)
    table.write_text("\n".join([head, rows[0][:-1] + "1"]) + "\n", encoding="utf-8")
    with pytest.raises(InputError, match=r"t.csv:2:reobserve: true although execution_skipped is true"):
        load_table(table)
