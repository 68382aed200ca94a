"""PNG plots of a run: the paper's Fig. 7 and Fig. 9 panels, a per-trial strip, and the admitted
relations' per-predicate recall (campaigns with imperfect perception).

What the run did not measure (execution with ``--no-execute``) is drawn as an empty slot
labelled "not measured", never as a zero bar.

matplotlib draws through its Agg canvas directly (no pyplot, no global backend
switch), so this works headless and leaves a caller's backend alone. Each function
returns the PNG bytes; metadata is stripped so the same trials give the same file.
Needs the ``eval`` extra (``pip install agrilogic[eval]``).
"""

from __future__ import annotations

import io
from collections.abc import Callable, Sequence

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure

from agrilogic.eval.metrics.measured import NotMeasured
from agrilogic.eval.metrics.paper import PUBLISHED
from agrilogic.eval.metrics.rate import Mean, Rate, Trials
from agrilogic.eval.metrics.sgg_recall import SggRecall
from agrilogic.eval.records.record import TrialRecord
from agrilogic.eval.report.tables import Report, value_of

PASS, FAIL, NONE = "#4c9a58", "#c8553d", "#d9d9d9"
BAR = "#4a78b0"
_PAPER_RATE = {p.key: p for p in PUBLISHED if ":" not in p.key and p.unit in ("rate", "s")}


def _figure(width_in: float, height_in: float) -> Figure:
    fig = Figure(figsize=(width_in, height_in), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _png(fig: Figure) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()


def _paper_value(key: str) -> float | None:
    pub = _PAPER_RATE.get(key)
    if pub is None:
        return None
    return float(pub.printed.split()[0])


def _label(ax: Axes, x: float, height: float, text: str, inside: bool) -> None:
    """A count on its bar: inside near the top (white), or above a short bar."""
    if inside:
        ax.text(x, height * 0.97, text, ha="center", va="top", fontsize=7, color="white")
    else:
        ax.text(x, height, text, ha="center", va="bottom", fontsize=7)


def _not_measured(ax: Axes, x: float, what: NotMeasured, y: float = 0.5) -> None:
    ax.text(x, y, f"not measured\n({what.reason})", ha="center", va="center", fontsize=7, color="#666",
            rotation=90)


def _rate_bars(ax: Axes, title: str, bars: Sequence[tuple[str, Rate | NotMeasured, float | None]]) -> None:
    xs = range(len(bars))
    values = [b[1].rate if isinstance(b[1], Rate) and b[1].denominator else 0.0 for b in bars]
    ax.bar(xs, values, color=BAR, width=0.6)
    for x, (_, rate, paper) in zip(xs, bars, strict=True):
        if isinstance(rate, NotMeasured):
            _not_measured(ax, x, rate)
            continue
        _label(ax, x, values[x], f"{rate.numerator}/{rate.denominator}", inside=values[x] > 0.12)
        if paper is not None:
            ax.plot([x], [paper], marker="D", mfc="none", mec="black", ms=6, ls="none")
    ax.set_xticks(list(xs), [b[0] for b in bars], fontsize=8)
    ax.set_ylim(0, 1.12)
    ax.set_title(title, fontsize=9)
    ax.grid(axis="y", alpha=0.3)


def fig7(report: Report, with_paper: bool = True) -> bytes:
    """Fig. 7: logical validity, decision accuracy, execution rates and execution time [s]."""
    fig = _figure(11.0, 3.0)
    axes = fig.subplots(1, 4, gridspec_kw={"width_ratios": [3, 4, 2, 2]})

    def bars(keys: Sequence[tuple[str, str]]) -> list[tuple[str, Rate | NotMeasured, float | None]]:
        return [(name, value_of(report, k), _paper_value(k) if with_paper else None) for name, k in keys]

    _rate_bars(axes[0], "Logical validity", bars((("PSR", "psr"), ("FnE", "fne"), ("CAS", "cas"))))
    _rate_bars(axes[1], "Decision accuracy",
               bars((("TPA", "tpa"), ("CDA", "cda"), ("TSA", "tsa"), ("HR", "hr"))))
    _rate_bars(axes[2], "Execution", bars((("ASR", "asr"), ("Succ.+safe", "ss"))))
    ax = axes[3]
    times = [("coop.", "time_coop"), ("non-coop.", "time_noncoop")]
    for x, (_, key) in enumerate(times):
        mean = report.values[key]
        if isinstance(mean, NotMeasured):
            ax.set_ylim(0, 1)
            ax.set_yticks([])
            _not_measured(ax, x, mean)
            continue
        assert isinstance(mean, Mean)
        height = mean.mean_s if mean.count else 0.0
        ax.bar([x], [height], color=BAR, width=0.6)
        _label(ax, x, height, f"n={mean.count}", inside=height > 0)
        paper = _paper_value(key) if with_paper else None
        if paper is not None:
            ax.plot([x], [paper], marker="D", mfc="none", mec="black", ms=6, ls="none")
    ax.set_xticks([0, 1], [n for n, _ in times], fontsize=8)
    ax.set_xlim(-0.6, 1.6)
    ax.set_ylabel("mean execution time [s]", fontsize=8)
    ax.set_title("Execution time", fontsize=9)
    ax.grid(axis="y", alpha=0.3)
    if with_paper:
        axes[0].plot([], [], marker="D", mfc="none", mec="black", ls="none", label="paper")
        axes[0].legend(fontsize=7, loc="lower left")
    return _png(fig)


def fig9(report: Report) -> bytes:
    """Fig. 9: raw vs validity-gated decision accuracy (left) and execution (right)."""
    fig = _figure(8.0, 3.0)
    left, right = fig.subplots(1, 2)
    _rate_bars(left, "Decision accuracy: raw vs validity-filtered",
               [("DA", value_of(report, "da"), None),
                ("VF-DA\n(V_strict)", value_of(report, "vf_da_strict"), None),
                ("VF-DA\n(V_plan)", value_of(report, "vf_da_plan"), None)])
    _rate_bars(right, "Execution: ASR vs validity-to-execution",
               [("ASR", value_of(report, "asr"), None), ("VEC\n(V_strict)", value_of(report, "vec_strict"), None),
                ("VEC\n(V_plan)", value_of(report, "vec_plan"), None)])
    return _png(fig)


#: The strip's rows: label and indicator.
STRIP_ROWS: tuple[tuple[str, Callable[[TrialRecord], bool | None]], ...] = (
    ("PSR", lambda t: t.psr), ("FnE", lambda t: t.fne), ("CAS", lambda t: t.cas),
    ("no HR", lambda t: not t.hallucination), ("TPA", lambda t: t.task_agrees),
    ("CDA", lambda t: t.coop_agrees), ("TSA", lambda t: t.target_agrees), ("DA", lambda t: t.decision_agrees),
    ("executed", lambda t: None if _withheld(t) else t.executed),
    ("success", lambda t: None if _withheld(t) else t.success),
    ("safe", lambda t: (not t.safety_risk) if t.executed else None),
)


def _withheld(t: TrialRecord) -> bool:
    """Nothing was executed on purpose: a skipped execution or a re-observe decision."""
    return t.execution_skipped or t.reobserve is True


#: Up to this many trials the strip labels each column with its trial id; beyond, the figure keeps
#: a fixed width and draws the columns unlabelled (a labelled strip of 100,000 trials would be a
#: 16,000-inch figure with 100,000 tick labels: minutes to draw).
STRIP_LABELLED = 200


def trial_strip(trials: Trials) -> bytes:
    """One column per trial (in table order), one row per indicator: green holds, red fails, grey n/a."""
    order: list[TrialRecord] = list(trials)
    grid = [[{True: 2, False: 0, None: 1}[fn(t)] for t in order] for _, fn in STRIP_ROWS]
    labelled = len(order) <= STRIP_LABELLED
    width = 0.16 * len(order) + 1.5 if labelled else 0.16 * STRIP_LABELLED + 1.5
    fig = _figure(max(6.0, width), 0.28 * len(STRIP_ROWS) + 1.3)
    ax = fig.subplots()
    ax.imshow(grid, cmap=ListedColormap([FAIL, NONE, PASS]), vmin=0, vmax=2, aspect="auto",
              interpolation="nearest")
    ax.set_yticks(range(len(STRIP_ROWS)), [label for label, _ in STRIP_ROWS], fontsize=7)
    if labelled:
        ax.set_xticks(range(len(order)), [t.trial_id for t in order], fontsize=5, rotation=90)
        ax.set_xticks([x - 0.5 for x in range(1, len(order))], minor=True)
    else:
        ax.set_xlabel(f"{len(order)} trials in table order (too many to label each)", fontsize=7)
    ax.set_yticks([y - 0.5 for y in range(1, len(STRIP_ROWS))], minor=True)
    ax.grid(which="minor", color="white", linewidth=0.6)
    ax.tick_params(which="minor", length=0)
    ax.set_title("Per-trial strip (green: holds, red: fails, grey: not applicable)", fontsize=9)
    return _png(fig)


def sgg_recall_bars(sgg: SggRecall) -> bytes:
    """Per-predicate recall of the admitted relations, one bar per K (R@50, R@K_rel)."""
    preds = list(sgg.predicates)
    fig = _figure(max(5.0, 1.2 * len(preds) + 2.0), 3.2)
    ax = fig.subplots()
    width = 0.8 / max(1, len(sgg.ks))
    for j, k in enumerate(sgg.ks):
        xs = [i + (j - (len(sgg.ks) - 1) / 2) * width for i in range(len(preds))]
        ys = [p.recall[k] or 0.0 for p in preds]
        ax.bar(xs, ys, width=width * 0.95, label=f"R@{k}", color=(BAR, "#9ab7d8", "#2f4f75")[j % 3])
        for x, y, p in zip(xs, ys, preds, strict=True):
            ax.text(x, y, "n/a" if p.recall[k] is None else f"{y:.2f}", ha="center", va="bottom", fontsize=6)
    ax.set_xticks(range(len(preds)), [f"{p.predicate}\n({p.gt_triplets} GT)" for p in preds], fontsize=8)
    ax.set_ylim(0, 1.12)
    ax.set_ylabel("recall", fontsize=8)
    ax.set_title(f"Admitted relations vs ground-truth FACTs, per predicate ({sgg.perception}, "
                 f"{sgg.scenes} scenes)", fontsize=9)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=7)
    return _png(fig)


def all_plots(report: Report, trials: Trials, prefix: str = "") -> dict[str, bytes]:
    """file name -> PNG bytes for every plot of the report (``prefix`` goes before each name)."""
    out = {"fig7.png": fig7(report), "fig9.png": fig9(report), "trials.png": trial_strip(trials)}
    if report.sgg is not None and report.sgg.scored:
        out["sgg_recall.png"] = sgg_recall_bars(report.sgg)
    return {prefix + name: png for name, png in out.items()}
