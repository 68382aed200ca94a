"""Matching a run against the published numbers: counts where printed, else the printed precision."""

from __future__ import annotations

import pytest

from agrilogic.eval.metrics.paper import Published
from agrilogic.eval.metrics.rate import Mean, Rate
from agrilogic.eval.report.versus import matches, render


def pub(printed: str, unit: str = "rate", num: int | None = None, den: int | None = None) -> Published:
    return Published("k", "label", printed, unit, "Table 5", num, den)  # type: ignore[arg-type]


def test_printed_counts_must_be_equal() -> None:
    assert matches(pub("0.82 (41/50)", num=41, den=50), Rate(41, 50))
    assert not matches(pub("0.82 (41/50)", num=41, den=50), Rate(82, 100))  # same rate, other counts
    assert not matches(pub("0.82 (41/50)", num=41, den=50), 41)


def test_without_counts_the_printed_decimals_decide() -> None:
    assert matches(pub("61.0", "percent"), Rate(25, 41))  # 60.98
    assert not matches(pub("61.0", "percent"), Rate(24, 39))  # 61.54
    assert matches(pub("0.92"), Rate(11, 12))
    assert matches(pub("9.8", "s"), Mean(88.2, 9))
    assert matches(pub("0.62", "p"), 0.6231)
    assert matches(pub("12", "count"), 12) and not matches(pub("12", "count"), 11)
    assert not matches(pub("0.0", "percent"), Rate(0, 0))  # undefined never matches


def test_render_follows_the_published_style() -> None:
    assert render(Rate(9, 11), "percent") == "81.8% (9/11)"
    assert render(Rate(9, 11), "rate") == "0.82 (9/11)"
    assert render(0.6231225, "p") == "0.623"
    assert render(Mean(19.6, 2), "s") == "9.8 s (n=2)"


def test_compare_computes_each_table_once(monkeypatch: pytest.MonkeyPatch) -> None:
    from pathlib import Path

    from agrilogic.eval.metrics import section4 as metrics
    from agrilogic.eval.records.table import load_table
    from agrilogic.eval.report import versus

    trials = load_table(Path(__file__).resolve().parents[3] / "examples" / "trials_paper.csv")
    expected = versus.compare(trials)
    calls: list[int] = []
    real = metrics.compute_all
    monkeypatch.setattr(metrics, "compute_all", lambda ts: calls.append(1) or real(ts))
    assert versus.compare(trials) == expected
    assert len(calls) == 1  # was once per published key of Tables 5, 7 and 13 (27 times)
    calls.clear()
    assert versus.compare(trials, {"all": real(trials)}) == expected and not calls
