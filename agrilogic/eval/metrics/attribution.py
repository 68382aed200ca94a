"""Cooperation-flip attribution (Section 4.2.1, Table 9) and Fisher's exact test.

A *flip* is a trial whose planned cooperation disagrees with the reference: a missed
cooperation (MC: required, not planned) or an unnecessary cooperative manipulation
(UCM: planned, not required). The paper's attribution is deductive, from the
FACT-closed planner:

* UCM in a hallucination-free plan -> a *false* ``occluded`` FACT was admitted;
* MC in a hallucination-free, action-sequence-consistent (CAS) plan -> the required
  ``occluded`` FACT was *missing*;
* any flip in a hallucination-flagged trial -> the reasoning channel;
* an MC that is hallucination-free but not CAS-consistent -> unattributed (the
  deduction needs CAS; the paper had none).

When a campaign logged both FACT sets, :func:`observed_cause` reads the cause off
them instead, so the two can be set side by side. The association between flips and
the hallucination flag is tested with a two-sided Fisher exact test
(``scipy.stats.fisher_exact``: the hypergeometric tail in floating point, linear in N; the
exact-fraction sums it replaced grew faster than linearly and took minutes at 100,000 trials;
they agree to 1e-9, tests/eval/metrics/test_attribution.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from agrilogic.eval.metrics.breakdown import tasks_present
from agrilogic.eval.metrics.rate import Rate, Trials, count
from agrilogic.eval.records.record import TrialRecord

FlipKind = Literal["missed", "unnecessary"]
Cause = Literal["missing_fact", "false_fact", "reasoning", "unattributed"]
KINDS: tuple[tuple[FlipKind, str], ...] = (("missed", "Missed cooperation (MC)"),
                                           ("unnecessary", "Unnecessary cooperation (UCM)"))
CAUSES: tuple[tuple[Cause, str], ...] = (
    ("missing_fact", "Missing occluded FACT"), ("false_fact", "False occluded FACT"),
    ("reasoning", "Hallucinated reasoning"), ("unattributed", "Unattributed"),
)
PERCEPTION_CAUSES: tuple[Cause, ...] = ("missing_fact", "false_fact")


@dataclass(frozen=True)
class Flip:
    """One cooperation flip with its deductive cause and, when logged, its observed cause."""

    trial_id: str
    task_ref: str
    kind: FlipKind
    cause: Cause
    observed: Cause | None


def flip_kind(t: TrialRecord) -> FlipKind | None:
    """MC, UCM, or None when the cooperation decision agrees."""
    if t.coop_agrees:
        return None
    return "missed" if t.coop_ref else "unnecessary"


def deductive_cause(t: TrialRecord, kind: FlipKind) -> Cause:
    """The paper's deductive attribution (Section 4.2.1)."""
    if t.hallucination:
        return "reasoning"
    if kind == "unnecessary":
        return "false_fact"
    return "missing_fact" if t.cas else "unattributed"


def observed_cause(t: TrialRecord, kind: FlipKind) -> Cause | None:
    """The cause read off the logged FACT sets, or None when they were not logged.

    MC: the ``occluded`` FACT is in the ground truth but was not admitted -> missing;
    it was admitted -> the planner ignored it (reasoning). UCM: admitted but not in the
    ground truth -> false; not admitted -> the push rests on nothing (reasoning).
    """
    gt, admitted = t.occluded_fact_gt, t.occluded_fact_admitted
    if gt is None or admitted is None:
        return None
    if kind == "missed":
        if not gt:
            return "unattributed"
        return "reasoning" if admitted else "missing_fact"
    if not admitted:
        return "reasoning"
    return "unattributed" if gt else "false_fact"


def flips(trials: Trials) -> tuple[Flip, ...]:
    """Every cooperation flip, in trial order."""
    out = []
    for t in trials:
        kind = flip_kind(t)
        if kind is not None:
            out.append(Flip(t.trial_id, t.task_ref, kind, deductive_cause(t, kind), observed_cause(t, kind)))
    return tuple(out)


# -- Fisher's exact test -------------------------------------------------------------
@dataclass(frozen=True)
class FisherResult:
    """Two-sided Fisher exact test of a 2x2 table ((a, b), (c, d)).

    ``odds_ratio`` is the sample odds ratio ad/bc (inf when bc = 0 < ad, NaN when both are 0).
    """

    table: tuple[tuple[int, int], tuple[int, int]]
    odds_ratio: float
    p_value: float


def fisher_exact(table: Sequence[Sequence[int]]) -> FisherResult:
    """Two-sided Fisher exact test: the sum of every hypergeometric table at most as likely as the observed.

    With the margins fixed, P(x) = C(r1, x) C(r2, c1 - x) / C(n, c1); ``scipy.stats.fisher_exact``
    sums the tail (its tie tolerance is a relative 1e-7 on P(x)).

    Raises:
        ValueError: not a 2x2 table of non-negative integers.
    """
    cells = [list(row) for row in table]
    if len(cells) != 2 or any(len(r) != 2 for r in cells) or any(
            not isinstance(v, int) or v < 0 for r in cells for v in r):
        raise ValueError(f"Fisher's test needs a 2x2 table of non-negative integers, got {table!r}")
    (a, b), (c, d) = cells
    fixed = ((a, b), (c, d))
    odds = a * d / (b * c) if b * c else (math.inf if a * d else math.nan)
    r1, r2, c1 = a + b, c + d, a + c
    n = r1 + r2
    if 0 in (r1, r2, c1, n - c1):
        return FisherResult(fixed, odds, 1.0)
    from scipy import stats  # here, not at the top: every agrilogic command imports this module

    p_value = float(stats.fisher_exact(fixed, alternative="two-sided").pvalue)
    return FisherResult(fixed, odds, min(p_value, 1.0))


# -- Table 9 -------------------------------------------------------------------------
@dataclass(frozen=True)
class Attribution:
    """Table 9 and the numbers of Section 4.7.

    Attributes:
        agreement: CDA, trials whose cooperation decision agrees.
        flips: every flip.
        table: kind -> cause -> count (deductive).
        observed: the same from the logged FACT sets, None unless every flip has them.
        perception: perception-attributable flips (missing or false FACT) / flips.
        oracle_bound: (agreements + perception flips) / N, the cooperation agreement that
            correct relational FACTs would bound (the paper's 0.96).
        flips_hallucinated, flips_grounded: flips among hallucination-flagged and
            hallucination-free trials (the rows of the Fisher table).
        fisher: flip vs hallucination flag.
        by_task: flips among each reference task's trials.
    """

    agreement: Rate
    flips: tuple[Flip, ...]
    table: dict[FlipKind, dict[Cause, int]]
    observed: dict[FlipKind, dict[Cause, int]] | None
    perception: Rate
    oracle_bound: Rate
    flips_hallucinated: Rate
    flips_grounded: Rate
    fisher: FisherResult
    by_task: dict[str, Rate]


def _tabulate(fl: Sequence[Flip], observed: bool) -> dict[FlipKind, dict[Cause, int]]:
    table: dict[FlipKind, dict[Cause, int]] = {k: {c: 0 for c, _ in CAUSES} for k, _ in KINDS}
    for f in fl:
        cause = f.observed if observed else f.cause
        assert cause is not None
        table[f.kind][cause] += 1
    return table


def attribute(trials: Trials) -> Attribution:
    """The cooperation-flip attribution of Section 4.7 over ``trials``."""
    fl = flips(trials)
    flipped = {f.trial_id for f in fl}
    perception = sum(1 for f in fl if f.cause in PERCEPTION_CAUSES)
    agreement = count(trials, lambda t: t.coop_agrees)
    hall = count(trials, lambda t: t.trial_id in flipped, within=lambda t: t.hallucination)
    grounded = count(trials, lambda t: t.trial_id in flipped, within=lambda t: not t.hallucination)
    fisher = fisher_exact(((hall.numerator, hall.denominator - hall.numerator),
                           (grounded.numerator, grounded.denominator - grounded.numerator)))
    by_task = {task: count([t for t in trials if t.task_ref == task], lambda t: t.trial_id in flipped)
               for task in tasks_present(trials)}
    logged = bool(fl) and all(f.observed is not None for f in fl)
    return Attribution(
        agreement=agreement, flips=fl, table=_tabulate(fl, observed=False),
        observed=_tabulate(fl, observed=True) if logged else None,
        perception=Rate(perception, len(fl)),
        oracle_bound=Rate(agreement.numerator + perception, len(trials)),
        flips_hallucinated=hall, flips_grounded=grounded, fisher=fisher, by_task=by_task,
    )
