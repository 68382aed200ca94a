"""The per-trial CSV loader on good and deliberately broken tables: every bad cell names
``file:line:column``."""

from __future__ import annotations

from pathlib import Path

import pytest

from agrilogic.errors import InputError, UnknownTokenError
from agrilogic.eval.records.table import COLUMNS, load_table

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
BROKEN = FIXTURES / "broken"


def test_good_table_reads_every_cell_form() -> None:
    a, b, c, d = load_table(FIXTURES / "good.csv")
    assert (a.trial_id, a.coop_pred, a.exec_time_s, a.abort_reason) == ("a", True, 8.5, None)
    assert (b.coop_ref, b.safety_risk, b.target_pred) == (False, True, "9")  # 1/0 booleans
    assert c.task_pred is None and c.coop_pred is None and c.target_pred is None  # planning failed
    assert c.coop_ref is True  # TRUE, any case
    assert c.abort_reason == "invalid_plan" and c.exec_time_s is None
    assert d.abort_reason == "infeasible" and d.rule_decision == ("prune", False, "6")
    assert b.rule_decision == ("thin", False, "9")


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
