"""What ``agrilogic report`` prints: the headline, Table 8's strata, the attribution and both readings."""

from __future__ import annotations

from pathlib import Path

from agrilogic.eval.records.table import load_table
from agrilogic.eval.report.tables import Report, build_report
from agrilogic.eval.report.terminal import attribution, strata, summary

ROOT = Path(__file__).resolve().parents[3]


def paper_report() -> Report:
    return build_report(load_table(ROOT / "examples" / "trials_paper.csv"), "paper")


def test_strata_print_table_8_with_counts() -> None:
    lines = strata(paper_report())
    assert lines[0].strip() == "task strata (Table 8):"
    assert lines[1].split()[:3] == ["Task", "N", "TPA"]
    thin = next(line for line in lines if "Thinning" in line)
    assert thin.split()[1] == "25" and "0.72 (18/25)" in thin and "0.36 (9/25)" in thin
    assert lines[-1].split()[:2] == ["Overall", "50"]


def test_attribution_summarises_table_9_and_section_4_7() -> None:
    text = "\n".join(attribution(paper_report()))
    assert "9 cooperation flips = 6 MC (4 missing occluded FACT, 2 hallucinated reasoning) + 3 UCM" in text
    assert "2/8 vs grounded 7/42" in text and "p = 0.62" in text and "0.96 (48/50)" in text
    assert "thinning 5/25" in text


def test_the_summary_orders_headline_strata_attribution_readings() -> None:
    lines = summary(paper_report())
    starts = [next(i for i, line in enumerate(lines) if key in line)
              for key in ("PSR 0.90", "task strata", "attribution (Table 9)", "readings (e =")]
    assert starts == sorted(starts)
    assert any("UEPR ours 1.00 (12/12), paper's reading 1.00 (12/12)" in line for line in lines)
    assert any("come out under: e = successful and safe over V_plan; e = successful over V_plan" in line
               for line in lines)
