"""Fisher's exact test (reference value and scipy) and the cooperation-flip attribution rules."""

from __future__ import annotations

import itertools
import math
import random
from fractions import Fraction

import pytest

from agrilogic.eval.metrics.attribution import attribute, deductive_cause, fisher_exact, flips, observed_cause
from agrilogic.eval.metrics.rate import Rate
from agrilogic.eval.records.record import TrialRecord


def test_fisher_reference_value_from_the_paper() -> None:
    # Section 4.7: flips in 2 of 8 hallucinated vs 7 of 42 fully grounded plans, p = 0.62.
    result = fisher_exact(((2, 6), (7, 35)))
    assert round(result.p_value, 2) == 0.62
    # By hand: with the margins fixed (8 hallucinated, 9 flips, N = 50), P(x) = C(8,x) C(42,9-x) / C(50,9)
    # is 0.178, 0.377, 0.302, 0.117, ... for x = 0, 1, 2, 3, ...; only x = 1 is more likely than the
    # observed x = 2, so the two-sided p sums x = 0 and x = 2..8.
    exact = Fraction(sum(math.comb(8, x) * math.comb(42, 9 - x) for x in (0, *range(2, 9))), math.comb(50, 9))
    assert result.p_value == pytest.approx(float(exact), rel=1e-9, abs=1e-15)
    assert result.odds_ratio == pytest.approx(2 * 35 / (6 * 7))


def _tables(max_n: int) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    out = []
    for n in range(max_n + 1):
        for a, b, c in itertools.product(range(n + 1), repeat=3):
            if a + b + c <= n:
                out.append(((a, b), (c, n - a - b - c)))
    return out


def test_fisher_agrees_with_scipy() -> None:
    stats = pytest.importorskip("scipy.stats")
    rng = random.Random(8)
    tables = _tables(8) + [((rng.randrange(40), rng.randrange(40)), (rng.randrange(40), rng.randrange(40)))
                            for _ in range(60)]
    for table in tables:
        ours = fisher_exact(table)
        theirs = stats.fisher_exact(table)
        assert ours.p_value == pytest.approx(float(theirs.pvalue), rel=1e-9, abs=1e-15), table
        (a, b), (c, d) = table
        if b * c and 0 not in (a + b, c + d, a + c, b + d):
            assert ours.odds_ratio == pytest.approx(float(theirs.statistic)), table


def exact_fisher(table: tuple[tuple[int, int], tuple[int, int]]) -> Fraction:
    """The two-sided p as an exact fraction (integer weights, no tie tolerance): the reference."""
    (a, b), (c, d) = table
    r1, r2, c1 = a + b, c + d, a + c
    if 0 in (r1, r2, c1, r1 + r2 - c1):
        return Fraction(1)
    observed = math.comb(r1, a) * math.comb(r2, c1 - a)
    tail = sum(w for x in range(max(0, c1 - r2), min(r1, c1) + 1)
               if (w := math.comb(r1, x) * math.comb(r2, c1 - x)) <= observed)
    return min(Fraction(tail, math.comb(r1 + r2, c1)), Fraction(1))


def test_fisher_agrees_with_the_exact_fractions() -> None:
    rng = random.Random(16)
    tables = _tables(7) + [((rng.randrange(300), rng.randrange(300)), (rng.randrange(300), rng.randrange(300)))
                           for _ in range(40)] + [((2, 6), (7, 35)), ((200, 600), (700, 3500))]
    for table in tables:
        assert fisher_exact(table).p_value == pytest.approx(float(exact_fisher(table)), rel=1e-9, abs=1e-15), table


def test_fisher_at_100000_trials_is_a_probability() -> None:
    # 2,000 copies of the paper's table (the exact sums took minutes at this size).
    result = fisher_exact(((4000, 12000), (14000, 70000)))
    assert 0.0 <= result.p_value <= 1.0 and result.odds_ratio == pytest.approx(4000 * 70000 / (12000 * 14000))


def test_fisher_edge_cases() -> None:
    assert fisher_exact(((0, 0), (3, 4))).p_value == 1.0
    assert math.isinf(fisher_exact(((3, 0), (0, 4))).odds_ratio)
    assert math.isnan(fisher_exact(((0, 0), (0, 0))).odds_ratio)
    with pytest.raises(ValueError, match="2x2"):
        fisher_exact(((1, 2, 3), (4, 5, 6)))
    with pytest.raises(ValueError, match="non-negative"):
        fisher_exact(((1, -2), (3, 4)))


def rec(tid: str, coop_ref: bool, coop_pred: bool, **over: object) -> TrialRecord:
    base: dict[str, object] = dict(
        trial_id=tid, task_ref="thin", task_pred="thin", coop_ref=coop_ref, coop_pred=coop_pred, target_ref="3",
        target_pred="3", psr=True, fne=True, cas=True, hallucination=False, executed=True, success=True,
        safety_risk=False, abort_reason=None, exec_time_s=None)
    base.update(over)
    return TrialRecord(**base)  # type: ignore[arg-type]


def test_deductive_rules_of_section_4_2_1() -> None:
    assert deductive_cause(rec("a", False, True), "unnecessary") == "false_fact"
    assert deductive_cause(rec("a", False, True, hallucination=True), "unnecessary") == "reasoning"
    assert deductive_cause(rec("a", True, False), "missed") == "missing_fact"
    assert deductive_cause(rec("a", True, False, hallucination=True), "missed") == "reasoning"
    # hallucination-free but not CAS-consistent: the deduction does not apply
    assert deductive_cause(rec("a", True, False, cas=False), "missed") == "unattributed"


def test_observed_cause_reads_the_fact_sets() -> None:
    def ev(gt: bool, admitted: bool, ref: bool, pred: bool) -> TrialRecord:
        return rec("a", ref, pred, occluded_fact_gt=gt, occluded_fact_admitted=admitted)

    assert observed_cause(ev(True, False, True, False), "missed") == "missing_fact"
    assert observed_cause(ev(True, True, True, False), "missed") == "reasoning"
    assert observed_cause(ev(False, True, False, True), "unnecessary") == "false_fact"
    assert observed_cause(ev(False, False, False, True), "unnecessary") == "reasoning"
    assert observed_cause(rec("a", True, False), "missed") is None


def test_attribution_counts_and_bound() -> None:
    trials = [
        rec("1", True, True), rec("2", False, False),
        rec("3", True, False),                                    # MC, missing FACT
        rec("4", False, True),                                    # UCM, false FACT
        rec("5", True, False, hallucination=True),                # MC, reasoning
        rec("6", False, False, hallucination=True),               # agrees, hallucinated
    ]
    a = attribute(trials)
    assert [f.trial_id for f in flips(trials)] == ["3", "4", "5"]
    assert a.agreement == Rate(3, 6)
    assert a.table["missed"] == {"missing_fact": 1, "false_fact": 0, "reasoning": 1, "unattributed": 0}
    assert a.table["unnecessary"]["false_fact"] == 1
    assert a.perception == Rate(2, 3)
    assert a.oracle_bound == Rate(5, 6)
    assert a.flips_hallucinated == Rate(1, 2) and a.flips_grounded == Rate(2, 4)
    assert a.fisher.table == ((1, 1), (2, 2))
    assert a.by_task == {"thin": Rate(3, 6)}
    assert a.observed is None  # no FACT sets logged
