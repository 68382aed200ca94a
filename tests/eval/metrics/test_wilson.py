"""The Wilson score interval (agrilogic.eval.metrics.wilson) against published values."""

from __future__ import annotations

import pytest

from agrilogic.eval.metrics.measured import NotMeasured
from agrilogic.eval.metrics.rate import Rate
from agrilogic.eval.metrics.wilson import wilson, with_interval


def test_known_values() -> None:
    # Newcombe (1998), Table I: 81/263 -> 0.2553-0.3662; 15/148 -> 0.0624-0.1605
    low, high = wilson(Rate(81, 263)) or (0, 0)
    assert (low, high) == (pytest.approx(0.2553, abs=1e-4), pytest.approx(0.3662, abs=1e-4))
    low, high = wilson(Rate(15, 148)) or (0, 0)
    assert (low, high) == (pytest.approx(0.0624, abs=1e-4), pytest.approx(0.1605, abs=1e-4))


def test_the_ends_are_not_empty_and_stay_in_range() -> None:
    low, high = wilson(Rate(0, 10)) or (1, 1)
    assert low == 0.0 and high == pytest.approx(0.2775, abs=1e-4)
    low, high = wilson(Rate(50, 50)) or (0, 0)
    assert high == 1.0 and low == pytest.approx(0.9287, abs=1e-4)
    assert wilson(Rate(0, 0)) is None


def test_written_beside_the_rate() -> None:
    assert with_interval(Rate(3, 4)) == "0.75 (3/4; 95% CI 0.30–0.95)"
    assert with_interval(Rate(0, 0)) == "n/a (0/0)"
    assert with_interval(NotMeasured("--no-execute")) == str(NotMeasured("--no-execute"))
