"""Collecting a results row: the status of a row that never ran, and TSA/DA read through gt_id."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from agrilogic.eval.metrics import Rate
from agrilogic.eval.planner_split import PlannerGroup
from agrilogic.eval.results_page import collect_row, mapped_agreement
from agrilogic.eval.results_rows import Row
from agrilogic.eval.trial import TrialRecord


def rec(tid: str, target_pred: str, task_pred: str = "harvest") -> TrialRecord:
    return TrialRecord(trial_id=tid, task_ref="harvest", task_pred=task_pred, coop_ref=False, coop_pred=False,
                       target_ref="7", target_pred=target_pred, psr=True, fne=True, cas=True, hallucination=False,
                       executed=False, success=False, safety_risk=False, abort_reason="infeasible", exec_time_s=None)


def raw(target: int, objects: list[dict[str, Any]]) -> dict[str, Any]:
    return {"plan": {"target_id": target}, "scene": {"predicted": {"objects": objects}}}


def test_targets_are_read_through_their_detections_ground_truth_id() -> None:
    objs = [{"id": 0, "gt_id": 7}, {"id": 1, "gt_id": 3}, {"id": 2}]  # 2: a false detection
    trials = (rec("a", "0"), rec("b", "1"), rec("c", "2"), rec("d", "0", task_pred="thin"))
    group = PlannerGroup("rules", trials, tuple(raw(int(t.target_pred or 0), objs) for t in trials))
    assert all(not t.target_agrees for t in trials)  # the logged comparison: perceived id vs ground-truth id
    assert mapped_agreement(group) == (Rate(2, 4), Rate(1, 4))  # a and d hit 7; d has the wrong task


def test_ids_that_already_are_ground_truth_ids_need_no_mapping() -> None:
    objs = [{"id": 7, "gt_id": 7}, {"id": 9}]
    group = PlannerGroup("rules", (rec("a", "7"),), (raw(7, objs),))
    assert mapped_agreement(group) is None


def test_a_row_without_a_campaign_is_not_run(tmp_path: Path) -> None:
    row = Row("rules-gt", "rules", "rules-asp_gt", ("--planner", "rules,asp"), "gt", 10)
    got = collect_row(row, tmp_path, tmp_path, tmp_path / "results", replay=False, cache={})
    assert got.status == "not run in this session" and not got.measured
    rby1 = Row("rules-rby1", "rules", "c", ("--planner", "rules"), "gt", 10, robot="../nowhere/model.urdf")
    assert collect_row(rby1, tmp_path, tmp_path, tmp_path, False, {}).status.startswith("skipped: ")
