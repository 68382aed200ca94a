"""The page's generated parts: ahead/behind with the reasons that apply, Table 6, the runs table."""

from __future__ import annotations

from pathlib import Path

from agrilogic.eval.records.table import load_table
from agrilogic.eval.report.tables import build_report
from agrilogic.eval.results.collect import RowResult
from agrilogic.eval.results.markdown import REASONS, paragraph, perception_table, runs_table
from agrilogic.eval.results.rows import Row

ROOT = Path(__file__).resolve().parents[3]
ROW = Row("rules-gt", "rules", "rules-asp_gt", ("--planner", "rules,asp"), "gt", 50)


def test_the_paper_table_is_neither_ahead_nor_behind() -> None:
    report = build_report(load_table(ROOT / "examples" / "trials_paper.csv"), "paper")
    text = "\n".join(paragraph([RowResult(ROW, "done", report)]))
    assert "ahead on nothing; behind on nothing" in text and "Why" not in text


def test_reasons_follow_the_direction() -> None:
    trials = [t for t in load_table(ROOT / "examples" / "trials_paper.csv") if not t.hallucination]
    text = "\n".join(paragraph([RowResult(ROW, "done", build_report(trials, "no HR"))]))
    assert "HR 0.0 vs 16.0" in text.split("behind on")[0]  # ahead: lower is better for HR
    assert REASONS["hr", True, "*"] in text and REASONS["hr", False, "*"] not in text


def test_a_planners_own_reason_wins() -> None:
    trials = load_table(ROOT / "examples" / "trials_paper.csv")
    worse = [t for t in trials if t.fne] [:30] + [t for t in trials if not t.fne]  # FnE 30/39 < 0.82
    text = "\n".join(paragraph([RowResult(ROW, "done", build_report(worse, "low FnE"))]))
    assert REASONS["fne", False, "rules"] in text and REASONS["fne", False, "*"] not in text


def test_unrun_rows_are_labelled_and_say_nothing_else() -> None:
    lines = runs_table([RowResult(ROW, "not run in this session")])
    assert lines[2] == "| rules-gt | gt | embedded | 0 / 50 | – | – | – | – | not run in this session |"
    assert paragraph([RowResult(ROW, "not run in this session")]) == [""]


def test_table_6_reads_the_eval_file_and_says_when_it_cannot(tmp_path: Path) -> None:
    text = "\n".join(perception_table(ROOT / "perception" / "shipped" / "sim-motifs" / "eval.json"))
    assert "| frequency baseline, sgdet |" in text and "| ceiling (ground truth vs itself) |" in text
    broken = tmp_path / "eval.json"
    broken.write_text("{not json")
    assert perception_table(broken)[0].startswith("Perception table not available")


def test_a_perceptions_reason_comes_before_the_general_one() -> None:
    trials = load_table(ROOT / "examples" / "trials_paper.csv")
    worse = [t for t in trials if not t.decision_agrees] + [t for t in trials if t.decision_agrees][:5]
    text = "\n".join(paragraph([RowResult(ROW, "done", build_report(worse, "low DA"))]))  # ROW is on gt
    assert REASONS["da", False, "gt"] in text and REASONS["da", False, "*"] not in text


def test_a_rows_own_reason_comes_before_its_planners() -> None:
    trials = load_table(ROOT / "examples" / "trials_paper.csv")
    worse = [t for t in trials if t.fne][:30] + [t for t in trials if not t.fne]  # FnE 30/39 < 0.82
    free = Row("llm-free-gt", "llm-free", "llm-free_gt", ("--planner", "llm", "--decoding", "free"), "gt", 50)
    text = "\n".join(paragraph([RowResult(free, "done", build_report(worse, "low FnE"))]))
    assert REASONS["fne", False, "llm-free"] in text and REASONS["fne", False, "*"] not in text


def test_the_page_starts_with_settings_then_a_five_line_summary_with_intervals() -> None:
    from agrilogic.eval.results.markdown import render, summary
    from agrilogic.eval.results.rows import Settings

    report = build_report(load_table(ROOT / "examples" / "trials_paper.csv"), "paper")
    results = [RowResult(ROW, "done", report), RowResult(Row("asp-gt", "asp", "rules-asp_gt", (), "gt", 50),
                                                         "not run in this session")]
    lines = summary(results)
    items = [line for line in lines if line.startswith("- ")]
    assert len(items) == 5
    assert items[1] == "- **DA** (paper 0.58 (29/50)): rules-gt 0.58 (29/50; 95% CI 0.44–0.71)"
    assert "1 of 2 rows measured" in "\n".join(lines)
    page = render(results, Settings(), "full", "now", "agrilogic results", ROOT / "nowhere.json")
    heads = [line for line in page.splitlines() if line.startswith("## ")]
    assert heads[:2] == ["## Summary", "## Runs"]
    assert page.index("seed 0") < page.index("## Summary")  # the settings paragraph comes first
    assert summary([RowResult(ROW, "not run in this session")])[2].startswith("No row has been measured")


def test_the_page_shows_closed_loop_rows_beside_the_single_shot_rows() -> None:
    from agrilogic.eval.results.markdown import render
    from agrilogic.eval.results.rows import Settings

    def raw(loop: str | None, pushes: int) -> dict:
        ex = {"executed": True, "success": True, "exec_time_s": 11.0, "safety_events": [],
              "pushes": [{"direction": "away", "contact_occluder": True, "occluder_displacement_m": 0.05,
                          "visible_fraction_before": 0.2, "visible_fraction_after": 0.8}] * pushes}
        if loop:
            ex["loop"] = {"protocol": loop, "observations": pushes, "extra_time_s": 2.5}
        return {"reference": {"task": "harvest", "cooperation": True, "target_id": 1, "cooperation_rule": "access",
                              "cooperation_occlusion": True}, "execution": ex, "config": {}}

    report = build_report(load_table(ROOT / "examples" / "trials_paper.csv"), "paper")
    closed = Row("asp-closed-gt", "asp", "asp-closed_gt", ("--planner", "asp"), "gt", 50, loop="closed")
    results = [RowResult(ROW, "done", report, raw=(raw(None, 1),)),
               RowResult(closed, "done", report, raw=(raw("closed", 2),))]
    page = render(results, Settings(), "full", "now", "agrilogic results", ROOT / "nowhere.json")
    assert "## Cooperation: single shot and closed loop" in page
    assert "| rules-gt | single | 1/1 | 1.00 | not recorded | not recorded | 11.0 |" in page
    assert "| asp-closed-gt | closed | 1/1 | 2.00 | 2.00 | 2.5 | 11.0 |" in page


def test_the_runs_table_names_every_commit_and_an_unlogged_campaign() -> None:
    report = build_report(load_table(ROOT / "examples" / "trials_paper.csv"), "paper")
    machine = {"cores": 2, "cpu": "x86", "python": "3.11"}
    runs = ({"command": "agrilogic campaign A", "wall_s": 120.0, "commit": "aaa1111", "machine": machine},
            {"command": "agrilogic campaign A", "wall_s": 3.0, "commit": "bbb2222", "machine": machine},
            {"command": "agrilogic campaign A", "wall_s": 2.0, "commit": "bbb2222", "machine": machine})
    line = runs_table([RowResult(ROW, "done", report, runs=runs, trials_wall_s=600.0)])[2]
    assert "| aaa1111, bbb2222 |" in line and "campaign 2.1 min" in line and "`agrilogic campaign A`" in line
    unlogged = runs_table([RowResult(ROW, "done", report, trials_wall_s=600.0)])[2]
    assert unlogged.count("not logged") == 4 and "10.0 min (trials); campaign not logged" in unlogged


def test_a_commit_that_added_no_trials_is_not_named() -> None:
    report = build_report(load_table(ROOT / "examples" / "trials_paper.csv"), "paper")
    machine = {"cores": 2, "cpu": "x86", "python": "3.11"}
    ran = {"command": "agrilogic campaign A", "wall_s": 60.0, "commit": "aaa1111", "machine": machine,
           "tail": ["run/trials.jsonl: 200 new record(s), 0 already there, 200 in all (rules, asp) in 60 s"]}
    resumed = {"command": "agrilogic campaign A", "wall_s": 2.0, "commit": "bbb2222", "machine": machine,
               "new_records": 0}
    line = runs_table([RowResult(ROW, "done", report, runs=(ran, resumed))])[2]
    assert "| aaa1111 |" in line and "bbb2222" not in line
    copied = runs_table([RowResult(ROW, "done", report, runs=(resumed,))])[2]
    assert "`agrilogic campaign A`" in copied and copied.count("not logged") == 1  # the commit only
