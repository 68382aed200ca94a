"""The 95 % Wilson score interval of a :class:`~agrilogic.eval.metrics.rate.Rate`, and a rate written with it.

Wilson (1927): for k successes in n trials, p = k/n and z the normal quantile,

    centre = (p + z^2 / 2n) / (1 + z^2 / n),   half = z / (1 + z^2 / n) * sqrt(p (1 - p) / n + z^2 / 4n^2).

Unlike the normal approximation it stays inside [0, 1] and is not empty at k = 0 or k = n, which
matters at the paper's N = 50 and at rates near 0 or 1.
"""

from __future__ import annotations

import math

from agrilogic.eval.metrics.measured import NotMeasured
from agrilogic.eval.metrics.rate import Mean, Rate

#: The two-sided 95 % normal quantile.
Z95 = 1.959963984540054


def wilson(rate: Rate, z: float = Z95) -> tuple[float, float] | None:
    """(low, high) of the Wilson score interval, or None when the denominator is 0."""
    n = rate.denominator
    if n == 0:
        return None
    p = rate.numerator / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def with_interval(value: Rate | Mean | NotMeasured) -> str:
    """``0.75 (3/4; 95% CI 0.30-0.95)`` for a rate; ``n/a (0/0)`` and other values as they print."""
    if not isinstance(value, Rate) or value.denominator == 0:
        return str(value)
    interval = wilson(value)
    assert interval is not None
    return f"{value.rate:.2f} ({value.numerator}/{value.denominator}; 95% CI {interval[0]:.2f}–{interval[1]:.2f})"
