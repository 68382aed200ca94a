"""The PNG plots: valid PNGs, drawn headless through Agg, byte-identical for the same trials."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

from agrilogic.eval import plots  # noqa: E402
from agrilogic.eval.tables import build_report  # noqa: E402
from agrilogic.eval.trial import load_table  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TRIALS = load_table(ROOT / "examples" / "trials_paper.csv")
REPORT = build_report(TRIALS, "paper")
PNG = b"\x89PNG\r\n\x1a\n"


def test_every_plot_is_a_png() -> None:
    out = plots.all_plots(REPORT, TRIALS)
    assert set(out) == {"fig7.png", "fig9.png", "trials.png"}
    for data in out.values():
        assert data.startswith(PNG) and len(data) > 2000


def test_plots_are_deterministic() -> None:
    assert plots.fig9(REPORT) == plots.fig9(REPORT)


def test_plots_draw_on_an_agg_canvas_without_pyplot() -> None:
    # pyplot would pick (and switch) a global backend; the plots draw on FigureCanvasAgg directly.
    source = Path(plots.__file__).read_text(encoding="utf-8")
    assert "pyplot" not in source.replace("no pyplot", "") and "FigureCanvasAgg(fig)" in source
