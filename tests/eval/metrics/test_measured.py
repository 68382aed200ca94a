"""Decision-only trials (--no-execute): execution metrics are 'not measured', never zeros; decisions count."""

from __future__ import annotations

import dataclasses
import re

import pytest

from agrilogic.eval.metrics import breakdown
from agrilogic.eval.metrics import section4 as m
from agrilogic.eval.metrics.measured import EXECUTION_KEYS, NO_EXECUTE, NotMeasured, execution_reason, not_measured
from agrilogic.eval.metrics.rate import Mean, Rate
from agrilogic.eval.records.record import TrialRecord
from agrilogic.eval.report.tables import build_report, build_tables


def rec(tid: str, **over: object) -> TrialRecord:
    base: dict[str, object] = dict(
        trial_id=tid, task_ref="thin", task_pred="thin", coop_ref=False, coop_pred=False, target_ref="3",
        target_pred="3", psr=True, fne=True, cas=True, hallucination=False, executed=False, success=False,
        safety_risk=False, abort_reason=None, exec_time_s=None, execution_skipped=True)
    base.update(over)
    return TrialRecord(**base)  # type: ignore[arg-type]


#: A decision-only run: two screened-and-skipped plans (one disagreeing), one gate abort.
SCREENED = (
    rec("1"),
    rec("2", target_pred="4", hallucination=True),
    rec("3", task_pred=None, coop_pred=None, target_pred=None, psr=False, cas=False, fne=False,
        abort_reason="invalid_plan", execution_skipped=False),
)


def test_not_measured_renders_and_serialises_with_its_reason() -> None:
    rate, mean = not_measured("asr", NO_EXECUTE), not_measured("time_coop", NO_EXECUTE)
    assert str(rate) == rate.as_percent() == "not measured (--no-execute)"
    assert rate.to_json() == {"numerator": None, "denominator": None, "rate": None,
                              "reason": "not measured (--no-execute)"}
    assert mean.to_json() == {"total_s": None, "count": None, "mean_s": None, "reason": "not measured (--no-execute)"}


def test_one_skipped_execution_is_enough_to_not_measure() -> None:
    assert execution_reason(SCREENED) == NO_EXECUTE
    assert execution_reason(SCREENED[2:]) is None  # an abort was measured: it happened before execution


def test_execution_metrics_are_not_measured_and_decision_metrics_are_counted() -> None:
    values = m.compute_all(SCREENED)
    for key in EXECUTION_KEYS:
        assert isinstance(values[key], NotMeasured), key
    assert isinstance(values["time_coop"], NotMeasured) and values["time_coop"].unit == "mean"
    # decisions are computed as usual, over every trial
    assert values["psr"] == Rate(2, 3) and values["v_plan"] == Rate(2, 3) and values["v_strict"] == Rate(1, 3)
    assert values["da"] == Rate(1, 3) and values["tsa"] == Rate(1, 3) and values["hr"] == Rate(1, 3)
    assert values["aborted"] == Rate(1, 3)
    # VF-DA (Eq. 36) needs only v_i and a_i: it stays measured
    assert values["vf_da_plan"] == Rate(1, 2) and values["vf_da_strict"] == Rate(1, 1)


def test_executed_trials_are_untouched() -> None:
    executed = [dataclasses.replace(t, executed=True, success=True, exec_time_s=3.0, execution_skipped=False)
                for t in SCREENED[:2]]
    values = m.compute_all(executed)
    assert values["asr"] == Rate(2, 2) and values["time_noncoop"] == Mean(6.0, 2)


def test_breakdowns_mark_execution_cells() -> None:
    overall = breakdown.by_task(SCREENED)[-1]
    assert isinstance(overall.rates["asr"], NotMeasured) and overall.rates["tpa"] == Rate(2, 3)
    out = breakdown.outcomes(SCREENED)
    assert isinstance(out["successful_safe"], NotMeasured) and isinstance(out["executed_failed"], NotMeasured)
    assert out["not_executed"] == Rate(2, 3) and out["aborted_invalid_plan"] == Rate(1, 3)
    rc = breakdown.rule_comparison(SCREENED)
    assert isinstance(rc.same_asr, NotMeasured) and isinstance(rc.same_ss, NotMeasured)
    assert rc.same == Rate(1, 3)


def test_no_table_shows_a_zero_where_nothing_was_measured() -> None:
    report = build_report(SCREENED, "screened")
    assert report.not_measured == NO_EXECUTE
    tables = {t.key: t for t in build_tables(report)}
    t5 = {row[0]: row[1] for row in tables["table5"].rows}
    assert t5["ASR (action success rate)"] == "not measured (--no-execute)"
    assert t5["Execution time, cooperative / non-cooperative plans"] == "not measured (--no-execute)"
    assert t5["DA (full-tuple agreement, Eq. 34)"] == "0.33 (1/3)"
    assert "--no-execute" in tables["table5"].note
    t11 = {row[0]: row[1:] for row in tables["table11"].rows}
    assert t11["Successful and safe execution"] == ("–", "not measured (--no-execute)")
    assert t11["Screened, not executed (--no-execute)"] == ("2", "66.7% (2/3)")
    strict, plan = tables["table13"].rows
    assert plan[1] == "50.0% (1/2)" and plan[2] == "not measured (--no-execute)"
    versus = tables["versus"]
    asr_row = next(r for r in versus.rows if r[0].startswith("ASR"))
    assert asr_row[3:] == ("not measured (--no-execute)", "–")
    assert re.search(r"\d+ not measured by this run", versus.note)
    overall = tables["table8"].rows[-1]
    assert overall[-2:] == ("not measured (--no-execute)", "not measured (--no-execute)")  # ASR, S&S


@pytest.mark.parametrize("over, field", [
    (dict(executed=True), "execution_skipped"),
    (dict(abort_reason="infeasible"), "execution_skipped"),
    (dict(task_pred=None, coop_pred=None, target_pred=None), "execution_skipped"),
])
def test_a_skipped_execution_must_be_consistent(over: dict[str, object], field: str) -> None:
    from agrilogic.eval.records.record import TrialConsistencyError

    with pytest.raises(TrialConsistencyError) as info:
        rec("x", **over)
    assert info.value.field == field
