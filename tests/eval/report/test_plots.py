"""The PNG plots: valid PNGs, drawn headless through Agg, byte-identical for the same trials."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

from agrilogic.eval.records.table import load_table  # noqa: E402
from agrilogic.eval.report import plots  # noqa: E402
from agrilogic.eval.report.tables import build_report  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]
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


def test_sgg_recall_bars_and_not_measured_panels() -> None:
    import dataclasses

    from agrilogic.eval.metrics.sgg_recall import PredicateRecall, SggRecall

    sgg = SggRecall("noise:mild", "scored", (50, 100), 3, {50: 0.5, 100: 0.6}, {50: 0.4, 100: 0.5},
                    (PredicateRecall("occluded", 4, 3, {50: 0.5, 100: 0.75}),
                     PredicateRecall("near", 0, 0, {50: None, 100: None})), "note")
    report = dataclasses.replace(REPORT, sgg=sgg)
    out = plots.all_plots(report, TRIALS, prefix="rules-")
    assert set(out) == {"rules-fig7.png", "rules-fig9.png", "rules-trials.png", "rules-sgg_recall.png"}
    assert out["rules-sgg_recall.png"].startswith(PNG)
    screened = [dataclasses.replace(t, executed=False, success=False, safety_risk=False, exec_time_s=None,
                                    abort_reason=None, execution_skipped=True) for t in TRIALS if t.planned]
    rep = build_report(screened, "screened")
    assert plots.fig7(rep).startswith(PNG) and plots.fig9(rep).startswith(PNG)
    assert plots.fig7(rep) != plots.fig7(build_report([t for t in TRIALS if t.planned], "executed"))


def _png_size(data: bytes) -> tuple[int, int]:
    import struct

    width, height = struct.unpack(">II", data[16:24])  # the IHDR chunk
    return width, height


def test_a_long_strip_keeps_a_bounded_width() -> None:
    import dataclasses

    many = [dataclasses.replace(t, trial_id=f"{t.trial_id}-{k}") for k in range(40) for t in TRIALS]
    assert len(many) == 2000 > plots.STRIP_LABELLED
    # Past STRIP_LABELLED trials the width stops growing (0.16 in per labelled trial: 2,000 would be 320 in).
    assert _png_size(plots.trial_strip(many[:1000]))[0] == _png_size(plots.trial_strip(many))[0]
    assert _png_size(plots.trial_strip(TRIALS))[0] < _png_size(plots.trial_strip(many))[0]
