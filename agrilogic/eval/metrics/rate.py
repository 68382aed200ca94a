"""The values a metric takes: a :class:`Rate` with its numerator and denominator, a :class:`Mean`
time, and :func:`count`, the share of trials for which an indicator holds.

Every Section 4 metric (:mod:`agrilogic.eval.metrics.section4`) is a :func:`count` over the
per-trial indicators of :class:`~agrilogic.eval.records.record.TrialRecord`; a metric the run did
not measure is a :class:`~agrilogic.eval.metrics.measured.NotMeasured` (together: :data:`Value`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from agrilogic.eval.metrics.measured import NotMeasured
from agrilogic.eval.records.record import TrialRecord

Trials = Sequence[TrialRecord]


@dataclass(frozen=True)
class Rate:
    """numerator / denominator, e.g. PSR = 45/50.

    ``rate`` is NaN when the denominator is 0 (rendered ``n/a (0/0)``).
    """

    numerator: int
    denominator: int

    def __post_init__(self) -> None:
        if not 0 <= self.numerator <= self.denominator:
            raise ValueError(f"a rate needs 0 <= numerator <= denominator, got {self.numerator}/{self.denominator}")

    @property
    def rate(self) -> float:
        return self.numerator / self.denominator if self.denominator else math.nan

    @property
    def percent(self) -> float:
        return 100.0 * self.rate

    def __str__(self) -> str:
        if not self.denominator:
            return f"n/a (0/{self.denominator})"
        return f"{self.rate:.2f} ({self.numerator}/{self.denominator})"

    def as_percent(self) -> str:
        """``82.0% (41/50)``, the style of Tables 7, 8 and 13."""
        if not self.denominator:
            return f"n/a (0/{self.denominator})"
        return f"{self.percent:.1f}% ({self.numerator}/{self.denominator})"

    def to_json(self) -> dict[str, float | int | None]:
        return {"numerator": self.numerator, "denominator": self.denominator,
                "rate": None if not self.denominator else self.rate}


@dataclass(frozen=True)
class Mean:
    """A mean time [s] over ``count`` trials (NaN when there are none)."""

    total_s: float
    count: int

    @property
    def mean_s(self) -> float:
        return self.total_s / self.count if self.count else math.nan

    def __str__(self) -> str:
        return f"{self.mean_s:.1f} s (n={self.count})" if self.count else "n/a (n=0)"

    def to_json(self) -> dict[str, float | int | None]:
        return {"total_s": self.total_s, "count": self.count, "mean_s": self.mean_s if self.count else None}


def count(trials: Trials, indicator: Callable[[TrialRecord], bool],
          within: Callable[[TrialRecord], bool] | None = None) -> Rate:
    """The share of trials (restricted to ``within``) for which ``indicator`` holds."""
    pool = [t for t in trials if within is None or within(t)]
    return Rate(sum(1 for t in pool if indicator(t)), len(pool))


Value = Rate | Mean | NotMeasured
