"""The top of report.md (agrilogic.eval.report.header): the settings, then five summary lines with 95 %
Wilson intervals."""

from __future__ import annotations

import json
from pathlib import Path

from agrilogic.eval.records.table import load_table
from agrilogic.eval.report.header import settings_markdown, summary_lines
from agrilogic.eval.report.tables import build_report
from agrilogic.eval.report.writer import write_report

ROOT = Path(__file__).resolve().parents[3]
PAPER = ROOT / "examples" / "trials_paper.csv"


def test_five_summary_lines_with_wilson_intervals() -> None:
    report = build_report(load_table(PAPER), "paper")
    lines = summary_lines(report)
    assert len(lines) == 5
    assert [line.split(":")[0] for line in lines] == ["- validity", "- decisions", "- execution", "- grounding",
                                                      "- cooperation flips"]
    assert "V_plan 0.82 (41/50; 95% CI 0.69–0.90)" in lines[0]
    assert "DA 0.58 (29/50; 95% CI 0.44–0.71)" in lines[1]
    assert "9 of 50 trials, perception-attributable 0.78 (7/9; 95% CI 0.45–0.94)" in lines[4]
    assert not any("nan" in line or "None" in line for line in lines)


def test_settings_come_from_the_campaign_json(tmp_path: Path) -> None:
    (tmp_path / "campaign.json").write_text(json.dumps({"seed": 3, "trials": 6, "trial": {"perception": "gt",
                                                        "width": 640, "robot": None, "rules": []}}))
    text = "\n".join(settings_markdown(tmp_path, "run"))
    assert "- `seed`: 3" in text and "- `trial.perception`: gt" in text and "- `trial.width`: 640" in text
    assert "- `trial.robot`: n/a (not set)" in text and "- `trial.rules`: (none)" in text
    assert "not recorded" in "\n".join(settings_markdown(None, "examples/trials_paper.csv"))


def test_report_md_starts_with_the_settings_and_the_summary(tmp_path: Path) -> None:
    files = write_report(load_table(PAPER), tmp_path / "rep", "examples/trials_paper.csv", plots=False)
    md = files.markdown.read_text(encoding="utf-8")
    heads = [line for line in md.splitlines() if line.startswith("## ")]
    assert heads[:2] == ["## Settings", "## Summary"]
    assert md.index("## Summary") < md.index("95% CI") < md.index(heads[2])


def test_a_hostile_campaign_json_is_shown_escaped_or_not_at_all(tmp_path: Path) -> None:
    (tmp_path / "campaign.json").write_text(json.dumps({"seed": "\ud800\x1b[31m", "trials": 1}))
    text = "\n".join(settings_markdown(tmp_path, "run"))
    assert "- `seed`: \\ud800\\x1b[31m" in text
    text.encode("utf-8")  # a report can write it
    (tmp_path / "campaign.json").write_text("[" * 100 + "]" * 100)
    assert "not recorded" in "\n".join(settings_markdown(tmp_path, "run"))
