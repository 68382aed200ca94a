"""One summary figure for RESULTS.md: the headline rates of every measured row beside the paper's.

Drawn through matplotlib's Agg canvas (headless; no pyplot), as an SVG without metadata so the
same numbers give the same file. Needs the ``eval`` extra; :func:`summary_svg` returns None
without matplotlib, or when no row was measured.
"""

from __future__ import annotations

import io
from collections.abc import Sequence

from agrilogic.eval.metrics.paper import PUBLISHED
from agrilogic.eval.metrics.rate import Rate
from agrilogic.eval.results.collect import RowResult

#: (key, label) of the bars, in Table 5's order.
METRICS: tuple[tuple[str, str], ...] = (("v_plan", "V_plan"), ("v_strict", "V_strict"), ("da", "DA"),
                                        ("cda", "CDA"), ("tsa", "TSA"), ("hr", "HR"), ("asr", "ASR"),
                                        ("ss", "Succ.+safe"))


def summary_svg(results: Sequence[RowResult]) -> bytes | None:
    """Grouped bars (one group per metric, one bar per measured row) with the paper's value as a diamond."""
    done = [r for r in results if r.report is not None]
    if not done:
        return None
    try:
        import matplotlib
        from matplotlib.backends.backend_svg import FigureCanvasSVG
        from matplotlib.figure import Figure
    except ImportError:  # pragma: no cover - only without the eval extra
        return None
    matplotlib.rcParams["svg.hashsalt"] = "agrilogic"  # stable element ids
    paper = {p.key: p for p in PUBLISHED if p.unit == "rate" and p.denominator}
    fig = Figure(figsize=(11, 4.2), layout="constrained")
    FigureCanvasSVG(fig)
    ax = fig.add_subplot()
    width = 0.8 / len(done)
    cmap = matplotlib.colormaps["tab20"]
    for i, r in enumerate(done):
        assert r.report is not None
        xs, ys = [], []
        for k, (key, _) in enumerate(METRICS):
            v = r.report.values.get(key)
            if isinstance(v, Rate) and v.denominator:
                xs.append(k - 0.4 + width * (i + 0.5))
                ys.append(v.rate)
        ax.bar(xs, ys, width=width * 0.95, color=cmap(i % 20), label=f"{r.row.key} (N={r.report.n})")
    for k, (key, _) in enumerate(METRICS):
        p = paper.get(key)
        if p is not None and p.denominator:
            ax.plot([k], [(p.numerator or 0) / p.denominator], marker="D", color="black", mfc="white", ms=8,
                    label="paper (N=50)" if k == 0 else None, zorder=5)
    ax.set_xticks(range(len(METRICS)), [label for _, label in METRICS])
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("rate")
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=7, ncol=2, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    buf = io.BytesIO()
    fig.savefig(buf, format="svg", metadata={"Date": None, "Creator": None})
    return buf.getvalue()
