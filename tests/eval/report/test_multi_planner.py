"""The multi-planner report: a side-by-side table, then one full section per planner, nothing mixed."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from agrilogic.eval.metrics import section4 as metrics
from agrilogic.eval.records.log import load_campaign
from agrilogic.eval.records.table import load_table
from agrilogic.eval.report.multi_planner import comparison_table, file_label, write_multi_report
from agrilogic.eval.report.planner_split import split

ROOT = Path(__file__).resolve().parents[3]
PAPER = load_table(ROOT / "examples" / "trials_paper.csv")
RUN = Path(__file__).resolve().parents[1] / "fixtures" / "run"


def two_planners() -> tuple[object, ...]:
    """The paper's table as two planners: the first 20 trials 'rules', the rest 'llm-free'."""
    return tuple(dataclasses.replace(t, planner="rules" if k < 20 else "llm-free") for k, t in enumerate(PAPER))


def test_each_column_is_its_planners_trials_alone(tmp_path: Path) -> None:
    trials = two_planners()
    files = write_multi_report(split(trials), tmp_path, "two.csv", plots=False)  # type: ignore[arg-type]
    table = files.comparison
    assert table.header == ("Metric", "rules", "llm-free")
    rows = {r[0]: r[1:] for r in table.rows}
    assert rows["N (trials)"] == ("20", "30")
    label = metrics.labels()["da"]
    assert rows[label] == (str(metrics.da(PAPER[:20])), str(metrics.da(PAPER[20:])))
    assert rows[label] != (str(metrics.da(PAPER)),) * 2  # not the mixed number
    data = json.loads(files.json.read_text(encoding="utf-8"))
    assert data["planners"] == ["rules", "llm-free"] and data["n"] == 50 and "metrics" not in data
    assert data["by_planner"]["rules"]["n"] == 20
    assert data["by_planner"]["llm-free"]["metrics"]["psr"] == metrics.psr(PAPER[20:]).to_json()
    md = files.markdown.read_text(encoding="utf-8")
    assert "## Planners side by side" in md and "# Planner rules" in md and "# Planner llm-free" in md
    assert "## rules: Field evaluation results (N = 20; paper Table 5)" in md
    html = files.html.read_text(encoding="utf-8")
    assert 'id="planner-rules"' in html and 'id="planner-llm-free"' in html and 'id="llm-free-table5"' in html


def test_plots_carry_the_planner_label(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    files = write_multi_report(split(two_planners()), tmp_path, "two.csv")  # type: ignore[arg-type]
    names = sorted(p.name for p in files.plots)
    kinds = ("fig7.png", "fig9.png", "trials.png")
    assert names == sorted(f"{lab}-{n}" for lab in ("rules", "llm-free") for n in kinds)
    assert files.html.read_text(encoding="utf-8").count("data:image/png;base64,") == 6


def test_campaign_records_keep_their_trial_sections(tmp_path: Path) -> None:
    log = load_campaign(RUN / "trials.jsonl")
    trials = tuple(dataclasses.replace(t, planner="asp" if t.trial_id == "t2" else "rules") for t in log.records)
    files = write_multi_report(split(trials, log.raw), tmp_path, "run", run_dir=RUN, plots=False)
    html = files.html.read_text(encoding="utf-8")
    assert html.index('id="planner-rules"') < html.index('id="trial-t1"') < html.index('id="planner-asp"')
    assert html.index('id="planner-asp"') < html.index('id="trial-t2"')


def test_a_metric_only_one_planner_has_is_a_dash() -> None:
    from agrilogic.eval.report.multi_planner import PlannerSection
    from agrilogic.eval.report.tables import build_report, build_tables

    on = [dataclasses.replace(t, reobserve=False) for t in PAPER[:5]]
    sections = []
    for label, trials in (("a", on), ("b", PAPER[5:10])):
        report = build_report(trials, label)
        sections.append(PlannerSection(label, report, build_tables(report), ()))
    rows = {r[0]: r[1:] for r in comparison_table(sections).rows}
    assert rows[metrics.labels()["re_observe"]] == ("0.00 (0/5)", "–")


def test_file_labels_are_safe() -> None:
    assert file_label("llm-free") == "llm-free" and file_label("a/b c") == "a_b_c"
