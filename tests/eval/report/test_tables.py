"""The report's tables: every rate cell carries its counts, and both denominators are labelled."""

from __future__ import annotations

import re
from pathlib import Path

from agrilogic.eval.records.table import load_table
from agrilogic.eval.report.tables import build_report, build_tables

ROOT = Path(__file__).resolve().parents[3]
REPORT = build_report(load_table(ROOT / "examples" / "trials_paper.csv"), "paper")
TABLES = {t.key: t for t in build_tables(REPORT)}
DECIMAL = re.compile(r"^\d+\.\d+%?$")


def test_tables_in_reading_order() -> None:
    assert list(TABLES) == ["table5", "table7", "table13", "table8", "table9", "flips", "table11", "table10",
                            "versus"]


def test_no_rate_without_its_counts() -> None:
    for key, table in TABLES.items():
        if key == "versus":
            continue  # its 'Paper' column is the paper's own printing
        for row in table.rows:
            for cell in row:
                assert not DECIMAL.match(cell), (key, row)  # a bare rate would match
                if re.match(r"^\d+\.\d+", cell) and not cell.endswith(")") and " s " not in cell:
                    raise AssertionError((key, row))


def test_table5_carries_counts_and_times() -> None:
    rows = {row[0]: row[1] for row in TABLES["table5"].rows}
    assert rows["PSR (precondition satisfaction rate)"] == "0.90 (45/50)"
    assert rows["UEPR (invalid plans blocked before execution, Eq. 33)"] == "1.00 (12/12)"
    assert rows["Execution time, cooperative / non-cooperative plans"] == "9.8 s (n=9) / 15.2 s (n=21)"


def test_table13_shows_both_denominators_labelled() -> None:
    t = TABLES["table13"]
    strict, plan = t.rows
    assert "V_strict" in strict[0] and "V_plan" in plan[0]
    assert strict[1:3] == ("64.1% (25/39)", "69.2% (27/39)")
    assert plan[1:] == ("61.0% (25/41)", "65.9% (27/41)", "29.6% (8/27)", "54.0% (27/50)")
    assert "V_plan" in t.note and "V_strict" in t.note


def test_table9_matches_the_paper_layout() -> None:
    t = TABLES["table9"]
    assert t.header == ("Cooperation outcome", "n", "Missing occluded FACT", "False occluded FACT",
                        "Hallucinated reasoning")
    assert t.rows[1:] == (("Missed cooperation (MC)", "6", "4", "0", "2"),
                          ("Unnecessary cooperation (UCM)", "3", "0", "3", "0"),
                          ("All cooperation flips", "9", "4", "3", "2"))
    assert "p = 0.623" in t.note and "0.96 (48/50)" in t.note


def test_the_sgg_table_lists_every_predicate_and_the_overall_recall() -> None:
    from agrilogic.eval.metrics.sgg_recall import PredicateRecall, SggRecall
    from agrilogic.eval.report.tables import sgg_table

    sgg = SggRecall("noise:mild", "scored", (50, 100), 3, {50: 0.5, 100: 0.625}, {50: 0.4, 100: 0.5},
                    (PredicateRecall("occluded", 4, 3, {50: 0.5, 100: 0.75}),
                     PredicateRecall("near", 0, 0, {50: None, 100: None})), "scored against the GT FACTs")
    t = sgg_table(sgg)
    assert t.header == ("Predicate", "GT triplets", "Scenes", "R@50", "R@100")
    assert t.rows == (("occluded", "4", "3", "0.50", "0.75"), ("near", "0", "0", "–", "–"),
                      ("All predicates (R@K)", "4", "3", "0.50", "0.62"),
                      ("Mean over predicates (mR@K)", "–", "3", "0.40", "0.50"))
    gt = sgg_table(SggRecall("gt", "by_construction", (), 0, {}, {}, (), "1.0 by construction"))
    assert gt.rows == () and "by construction" in gt.note
    assert "sgg_recall" not in TABLES  # a plain table has no scene graphs


def test_an_odds_ratio_that_is_not_a_number_is_said_in_words(tmp_path: Path) -> None:
    import math

    from agrilogic.eval.report.tables import odds_ratio_text

    assert odds_ratio_text(2.5) == "2.50"
    assert odds_ratio_text(math.nan) == "n/a: ad = bc = 0 in the 2x2 table"
    assert odds_ratio_text(math.inf) == "unbounded: bc = 0 < ad"
    lines = (ROOT / "examples" / "trials_paper.csv").read_text(encoding="utf-8").splitlines()
    one = tmp_path / "one.csv"
    one.write_text("\n".join(lines[:2]) + "\n", encoding="utf-8")  # one trial, no flip: ad = bc = 0
    report = build_report(load_table(one), "one")
    assert math.isnan(report.attribution.fisher.odds_ratio)
    note = {t.key: t for t in build_tables(report)}["table9"].note
    assert "odds ratio n/a: ad = bc = 0 in the 2x2 table" in note and "nan" not in note
