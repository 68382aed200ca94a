"""Both readings of the paper's ambiguous definitions: the verdict worked out from its aggregates,
the table and the JSON, and a decision-only run."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from agrilogic.eval.metrics.section4 import compute_all
from agrilogic.eval.records.table import load_table
from agrilogic.eval.report.readings import PaperAggregates, paper_verdicts, reading_rows, readings_table, verdict_text
from agrilogic.eval.report.tables import build_report
from agrilogic.eval.report.writer import write_report

PAPER_CSV = Path(__file__).resolve().parents[3] / "examples" / "trials_paper.csv"


def test_only_v_plan_prints_the_papers_numbers_and_safe_needs_fewer_invalid_executions() -> None:
    v = {(x.execution, x.validity): x for x in paper_verdicts()}
    assert not v["safe", "strict"].reproduces and not v["success", "strict"].reproduces  # no k/39 is 65.9
    assert v["safe", "plan"].reproduces and v["success", "plan"].reproduces
    assert v["safe", "plan"].invalid_executed == 1  # 28 successful-and-safe, 27 inside V_plan
    assert v["success", "plan"].invalid_executed == 3  # 30 successes, 27 inside V_plan
    assert v["safe", "plan"].coincide_when_risk_fails_fne and v["success", "plan"].coincide_when_risk_fails_fne
    assert "examples/trials_paper.csv" in verdict_text()


def test_the_verdict_can_fail() -> None:
    """With other aggregates (a VEC no count over 41 prints) nothing reproduces."""
    odd = PaperAggregates(printed=(66.6, 29.6, 54.0))
    assert not any(x.reproduces for x in paper_verdicts(odd))
    assert verdict_text(paper_verdicts(odd)).startswith("No reading")


def test_on_the_paper_table_both_readings_give_the_printed_values() -> None:
    trials = load_table(PAPER_CSV)
    values = compute_all(trials)
    for key in ("vec_plan", "vec_success_plan"):
        assert values[key].as_percent() == "65.9% (27/41)"  # type: ignore[union-attr]
    for key in ("ari_plan", "ari_success_plan"):
        assert values[key].as_percent() == "29.6% (8/27)"  # type: ignore[union-attr]
    rows = reading_rows(values)
    assert len(rows) == 3 * 2 * 2 + 2
    assert rows[-1][-2:] == ("1.00 (12/12)", "1.00 (12/12)")  # the paper's UEPR reading
    table = readings_table(build_report(trials, "paper"))
    assert table.key == "readings" and "V_plan" in table.note


def test_the_readings_part_when_a_risky_success_is_valid(tmp_path: Path) -> None:
    trials = list(load_table(PAPER_CSV))
    i = next(i for i, t in enumerate(trials) if t.success and t.safety_risk)
    trials[i] = replace(trials[i], psr=True, fne=True, cas=True, hallucination=False)
    values = compute_all(trials)
    assert str(values["vec_plan"]) == "0.64 (27/42)" and str(values["vec_success_plan"]) == "0.67 (28/42)"
    files = write_report(trials, tmp_path / "r", "risky", plots=False)
    data = json.loads(files.json.read_text())
    assert data["metrics"]["vec_success_plan"]["numerator"] == 28
    assert data["metrics"]["uepr_paper"]["numerator"] == data["metrics"]["uepr_paper"]["denominator"]
    assert data["tables"]["readings"]["rows"][0][1].startswith("e = successful and safe")
    assert {v["e"] for v in data["readings"]["verdicts"]} == {"successful and safe", "successful"}
    md = files.markdown.read_text()
    assert "both readings" in md and "UEPR, the paper's reading" in md
    assert "Reading of e_i" in files.html.read_text()


def test_a_decision_only_run_does_not_measure_either_reading() -> None:
    trials = [replace(t, execution_skipped=True, executed=False, success=False, safety_risk=False,
                      abort_reason=None, exec_time_s=None) for t in load_table(PAPER_CSV)]
    values = compute_all(trials)
    for key in ("vec_success_plan", "ari_success_strict", "p_ve_success_plan", "uepr_paper"):
        assert str(values[key]).startswith("not measured")
