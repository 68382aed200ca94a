"""A metric's value: a rate renders like the paper (``0.82 (41/50)``), as a percentage and as JSON,
and refuses a numerator above its denominator."""

from __future__ import annotations

import math

import pytest

from agrilogic.eval.metrics.rate import Rate


def test_rate_renders_like_the_paper() -> None:
    assert str(Rate(41, 50)) == "0.82 (41/50)"
    assert Rate(41, 50).as_percent() == "82.0% (41/50)"
    assert str(Rate(12, 12)) == "1.00 (12/12)"
    assert str(Rate(0, 0)) == "n/a (0/0)" and math.isnan(Rate(0, 0).rate)
    assert Rate(3, 4).to_json() == {"numerator": 3, "denominator": 4, "rate": 0.75}
    assert Rate(0, 0).to_json()["rate"] is None
    with pytest.raises(ValueError):
        Rate(5, 4)
