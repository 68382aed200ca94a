"""Collecting a results row: the status of a row that never ran."""

from __future__ import annotations

from pathlib import Path

from agrilogic.eval.results.collect import collect_row
from agrilogic.eval.results.rows import Row


def test_a_row_without_a_campaign_is_not_run(tmp_path: Path) -> None:
    row = Row("rules-gt", "rules", "rules-asp_gt", ("--planner", "rules,asp"), "gt", 10)
    got = collect_row(row, tmp_path, tmp_path, tmp_path / "results", replay=False, cache={})
    assert got.status == "not run in this session" and not got.measured
    rby1 = Row("rules-rby1", "rules", "c", ("--planner", "rules"), "gt", 10, robot="../nowhere/model.urdf")
    assert collect_row(rby1, tmp_path, tmp_path, tmp_path, False, {}).status.startswith("skipped: ")
