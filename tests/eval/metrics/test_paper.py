"""The paper's own aggregates, reconstructed from a consistent 50-trial table (examples/trials_paper.csv).

The paper publishes aggregates only. examples/trials_paper.csv is one per-trial table
(11 H / 14 P / 25 T, 14 cooperative) that reproduces them; this file checks each number
with the metric functions and documents what no table can reproduce.

Reproduced exactly (81 of the 82 numbers in agrilogic/eval/metrics/paper.py):
  Section 4.3 mix; Table 5 and Table 7 (every rate with its counts, both execution times,
  UEPR 12/12); Table 8 (every cell, per task and overall); Table 9 (every cell); Section 4.7
  (2/8 vs 7/42, Fisher p = 0.62, 7/9 perception-attributable, the 0.96 bound, 5/25, 2/11 and
  2/14 flips per task); Table 10 except one cell (38/50 same action, 12/50 different, 0.92 =
  11/12 valid alternatives); Table 11 (28, 2, 12, 8); Table 13 (all eleven columns, the last
  four over V_plan).

Not reproducible by any table:
  * Table 10 "execution outcome 0.81" of the 38 same-action trials: no k/38 rounds to 0.81
    (30/38 = 0.79, 31/38 = 0.82), and the paper names no other denominator. Here it is
    ASR 25/38 (and 23/38 successful-and-safe).
  * VF-DA 61.0 and VEC 65.9 over V_strict as Eqs. (36)-(37) are written: no k/39 gives
    either (they are 25/41 and 27/41, i.e. over V_plan). Over V_strict this table gives
    64.1 (25/39) and 69.2 (27/39); ARI (8/27) and P(v and e) (27/50) come out the same both ways.

Forced by the published counts, so present in the table (each is a contradiction between
two of the paper's own definitions, not a choice made here):
  * V_plan = FnE = 41 but only 30 trials executed: 14 trials pass PSR, FnE and CAS yet were
    aborted, among them all 8 "physical infeasibility" aborts (FnE = 1) and 6 of the 12
    "invalid logical plan" aborts (2 of them hallucination-flagged, 4 fully valid by the flags).
  * VEC 27/41 with 28 successful-and-safe trials: one successful-and-safe trial fails FnE.
  * DA = 29 with TPA 45, CDA 41, TSA 41 leaves overlaps of only 2 among the disagreements; with
    "same action" = (task, target) and 38 such trials, 3 of the 5 task disagreements keep the
    reference target and no cooperation flip has a wrong task or target.
  * No trial without a plan fits: it would fail TPA and TSA together.
  * e_i is "execution success" in Eq. (37) and "successful and safe" in the VEC definition; the
    table makes both readings give 27 (the 2 safety-risk successes fail FnE).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

from agrilogic.eval.metrics import breakdown
from agrilogic.eval.metrics import section4 as m
from agrilogic.eval.metrics.attribution import attribute
from agrilogic.eval.metrics.paper import PUBLISHED
from agrilogic.eval.metrics.rate import Mean, Rate
from agrilogic.eval.records.record import TrialRecord
from agrilogic.eval.records.table import load_table
from agrilogic.eval.report.versus import compare, resolve

ROOT = Path(__file__).resolve().parents[3]
TRIALS = load_table(ROOT / "examples" / "trials_paper.csv")
NOT_REPRODUCIBLE = {"table10:same_exec"}


def counts(rate: object) -> tuple[int, int]:
    assert isinstance(rate, Rate)
    return rate.numerator, rate.denominator


def test_mix_of_section_4_3() -> None:
    assert len(TRIALS) == 50
    assert [sum(t.task_ref == k for t in TRIALS) for k in ("harvest", "prune", "thin")] == [11, 14, 25]
    assert sum(t.coop_ref for t in TRIALS) == 14


@pytest.mark.parametrize("fn, expected", [
    (m.psr, (45, 50)), (m.fne, (41, 50)), (m.cas, (45, 50)), (m.v_plan, (41, 50)), (m.v_strict, (39, 50)),
    (m.da, (29, 50)), (m.tpa, (45, 50)), (m.cda, (41, 50)), (m.tsa, (41, 50)), (m.hr, (8, 50)),
    (m.asr, (30, 50)), (m.successful_and_safe, (28, 50)), (m.uepr, (12, 12)), (m.aborted, (20, 50)),
])
def test_tables_5_and_7(fn: Callable[[list[TrialRecord]], Rate], expected: tuple[int, int]) -> None:
    assert counts(fn(list(TRIALS))) == expected


def test_execution_times_of_table_5() -> None:
    coop, noncoop = m.exec_time(TRIALS, True), m.exec_time(TRIALS, False)
    assert isinstance(coop, Mean) and f"{coop.mean_s:.1f}/{noncoop.mean_s:.1f}" == "9.8/15.2"


def test_table_13_over_v_plan_as_printed() -> None:
    assert counts(m.vf_da(TRIALS, "plan")) == (25, 41) and f"{m.vf_da(TRIALS, 'plan').percent:.1f}" == "61.0"
    assert counts(m.vec(TRIALS, "plan")) == (27, 41) and f"{m.vec(TRIALS, 'plan').percent:.1f}" == "65.9"
    assert counts(m.ari(TRIALS, "plan")) == (8, 27) and f"{m.ari(TRIALS, 'plan').percent:.1f}" == "29.6"
    assert counts(m.p_valid_and_executed(TRIALS, "plan")) == (27, 50)


def test_table_13_over_v_strict_cannot_match_for_vf_da_and_vec() -> None:
    assert counts(m.vf_da(TRIALS, "strict")) == (25, 39) and counts(m.vec(TRIALS, "strict")) == (27, 39)
    assert all(f"{100 * k / 39:.1f}" not in ("61.0", "65.9") for k in range(40))
    assert counts(m.ari(TRIALS, "strict")) == (8, 27) and counts(m.p_valid_and_executed(TRIALS, "strict")) == (27, 50)


def test_both_readings_of_e_give_27() -> None:
    assert sum(t.valid_plan and t.success for t in TRIALS) == 27
    assert sum(t.valid_plan and t.successful_and_safe for t in TRIALS) == 27


def test_table_8_cells() -> None:
    rows = {r.task: r for r in breakdown.by_task(TRIALS)}
    printed = {"harvest": "90.9 81.8 90.9 18.2 81.8 81.8", "prune": "85.7 85.7 92.9 0.0 78.6 71.4",
               "thin": "92.0 80.0 72.0 24.0 40.0 36.0", "overall": "90.0 82.0 82.0 16.0 60.0 56.0"}
    for task, cells in printed.items():
        ours = " ".join(f"{rows[task].rates[k].percent:.1f}" for k, _ in breakdown.STRATIFIED_COLUMNS)
        assert ours == cells, task
    assert [rows[k].n for k in ("harvest", "prune", "thin", "overall")] == [11, 14, 25, 50]


def test_table_9_and_section_4_7() -> None:
    a = attribute(TRIALS)
    assert a.agreement == Rate(41, 50)
    assert a.table["missed"] == {"missing_fact": 4, "false_fact": 0, "reasoning": 2, "unattributed": 0}
    assert a.table["unnecessary"] == {"missing_fact": 0, "false_fact": 3, "reasoning": 0, "unattributed": 0}
    assert a.flips_hallucinated == Rate(2, 8) and a.flips_grounded == Rate(7, 42)
    assert round(a.fisher.p_value, 2) == 0.62
    assert a.perception == Rate(7, 9) and a.oracle_bound == Rate(48, 50)
    assert a.by_task == {"harvest": Rate(2, 11), "prune": Rate(2, 14), "thin": Rate(5, 25)}


def test_tables_10_and_11() -> None:
    rc = breakdown.rule_comparison(TRIALS)
    assert rc.same == Rate(38, 50) and rc.different == Rate(12, 50)
    assert rc.different_valid_plan == Rate(11, 12) and f"{rc.different_valid_plan.rate:.2f}" == "0.92"
    assert rc.same_asr == Rate(25, 38)  # the paper's 0.81 is no k/38:
    assert all(f"{k / 38:.2f}" != "0.81" for k in range(39))
    assert {k: v.numerator for k, v in breakdown.outcomes(TRIALS).items()} == {
        "successful_safe": 28, "successful_risk": 2, "executed_failed": 0,
        "aborted_invalid_plan": 12, "aborted_infeasible": 8, "re_observe": 0, "not_executed": 0}


def test_the_forced_inconsistencies_are_the_documented_ones() -> None:
    def n(pred: Callable[[TrialRecord], bool]) -> int:
        return sum(1 for t in TRIALS if pred(t))

    assert n(lambda t: t.valid_plan and not t.executed) == 14
    assert n(lambda t: t.abort_reason == "infeasible" and t.fne) == 8
    assert n(lambda t: t.abort_reason == "invalid_plan" and t.valid_strict) == 4
    assert n(lambda t: t.successful_and_safe and not t.fne) == 1
    assert n(lambda t: not t.planned) == 0
    assert n(lambda t: not t.task_agrees and t.target_agrees) == 3


def test_every_published_number_but_the_documented_ones_is_reproduced() -> None:
    rows = compare(TRIALS)
    assert len(rows) == len(PUBLISHED) == 82
    assert {r.published.key for r in rows if not r.match} == NOT_REPRODUCIBLE


def test_every_transcription_names_its_source_and_resolves() -> None:
    for pub in PUBLISHED:
        assert pub.source.startswith(("Table ", "Section ")), pub
        resolve(pub.key, TRIALS)
    with pytest.raises(KeyError):
        resolve("table99:nothing", TRIALS)


def test_records_are_plain_values() -> None:
    assert all(isinstance(t, TrialRecord) for t in TRIALS)
