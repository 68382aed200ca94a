"""The page's summary figure: an SVG of the headline rates, the same bytes for the same numbers."""

from __future__ import annotations

from pathlib import Path

from agrilogic.eval.records.table import load_table
from agrilogic.eval.report.tables import build_report
from agrilogic.eval.results.collect import RowResult
from agrilogic.eval.results.plot import summary_svg
from agrilogic.eval.results.rows import Row

ROOT = Path(__file__).resolve().parents[3]
ROW = Row("rules-gt", "rules", "rules-asp_gt", ("--planner", "rules,asp"), "gt", 50)


def test_no_measured_row_no_figure() -> None:
    assert summary_svg([RowResult(ROW, "not run in this session")]) is None


def test_the_figure_is_deterministic_svg() -> None:
    report = build_report(load_table(ROOT / "examples" / "trials_paper.csv"), "paper")
    a = summary_svg([RowResult(ROW, "done", report)])
    assert a is not None and a.lstrip().startswith(b"<?xml") and b"<svg" in a
    assert b"rules-gt (N=50)" in a and b"paper (N=50)" in a
    assert summary_svg([RowResult(ROW, "done", report)]) == a
