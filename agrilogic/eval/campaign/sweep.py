"""The sensitivity sweep over relation quality: one campaign per relation-error scale
(``noise:PRESET@SCALE``), then the decision and execution metrics per scale, as JSON, Markdown
and one plot."""

from __future__ import annotations

import dataclasses
import io
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, TextIO

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.eval.campaign.definition import Campaign
from agrilogic.eval.campaign.executors import Executor
from agrilogic.eval.campaign.runner import PLANNERS_DIR, run_campaign
from agrilogic.eval.metrics.section4 import compute_all
from agrilogic.eval.records.log import load_campaign
from agrilogic.eval.records.log_writer import LOG_NAME, TrialLog, record_key, write_json
from agrilogic.eval.records.trial_json import TrialJson

SWEEP_METRICS = (("da", "DA"), ("cda", "CDA"), ("v_plan", "V_plan"), ("hr", "HR"), ("asr", "ASR"),
                 ("ss", "successful+safe"))


def _relation_quality(records: Sequence[TrialJson]) -> dict[str, float | None]:
    """Recall and precision of the admitted ``occluded`` FACTs against the ground truth."""
    tp = fn = fp = 0
    for r in records:
        gt = {a for a in r["facts"]["ground_truth"] if a.startswith("rel(") and ",occluded," in a}
        ad = {a for a in r["facts"]["admitted"] if a.startswith("rel(") and ",occluded," in a}
        tp, fn, fp = tp + len(gt & ad), fn + len(gt - ad), fp + len(ad - gt)
    return {"occluded_recall": tp / (tp + fn) if tp + fn else None,
            "occluded_precision": tp / (tp + fp) if tp + fp else None}


def run_sweep(campaign: Campaign, preset: str, scales: Sequence[float], out: str | Path,
              executor_factory: Callable[[], Executor] | None = None, progress: bool = True, plots: bool = True,
              stream: TextIO | None = None) -> dict[str, Any]:
    """One campaign per relation-error scale (``noise:PRESET@SCALE``), then metrics per scale.

    Writes ``sweep.json``, ``sweep.md`` and ``sweep.png`` (unless ``plots`` is False or
    matplotlib is missing) into ``out``; each scale's campaign lives in ``out/q<SCALE>/`` and
    is resumable like any campaign.
    """
    root = Path(out)
    root.mkdir(parents=True, exist_ok=True)
    if not scales:
        raise InputError("--scales", "give at least one scale")
    rows: list[dict[str, Any]] = []
    for q in scales:
        if q < 0:
            raise InputError("--scales", f"scales must be >= 0, got {q:g}")
        trial = dataclasses.replace(campaign.trial, perception=f"noise:{preset}@{q:g}")
        sub = dataclasses.replace(campaign, trial=trial)
        run_dir = root / f"q{q:g}"
        executor = executor_factory() if executor_factory else None
        run_campaign(sub, run_dir, executor, progress=progress, stream=stream)
        raw = TrialLog(run_dir / LOG_NAME).records()
        for p in campaign.planners:
            mine = [r for r in raw if record_key(r)[1] == p.label]
            if not mine:
                continue
            path = run_dir / (f"{PLANNERS_DIR}/{p.label}/{LOG_NAME}" if len(campaign.planners) > 1 else LOG_NAME)
            values = compute_all(load_campaign(path).records)
            row: dict[str, Any] = {"scale": q, "planner": p.label, "n": len(mine), **_relation_quality(mine)}
            for key, _ in SWEEP_METRICS:
                rate = values[key]
                row[key] = rate.to_json()
            rows.append(row)
    result = {"preset": preset, "scales": list(scales), "planners": [p.label for p in campaign.planners],
              "rows": rows}
    write_json(root / "sweep.json", result)
    write_atomic(root / "sweep.md", sweep_markdown(result))
    if plots:
        png = sweep_plot(result)
        if png is not None:
            write_atomic(root / "sweep.png", png)
            result["plot"] = str(root / "sweep.png")
    return result


def _fmt(rate: Mapping[str, Any]) -> str:
    if rate.get("reason"):  # not measured (--no-execute)
        return str(rate["reason"])
    if not rate["denominator"]:
        return "n/a (0/0)"
    return f"{rate['rate']:.2f} ({rate['numerator']}/{rate['denominator']})"


def sweep_markdown(result: Mapping[str, Any]) -> str:
    head = ["scale", "planner", "occluded recall", "occluded precision", *[name for _, name in SWEEP_METRICS]]
    lines = [f"# Sensitivity sweep: relation errors of `{result['preset']}` scaled", "",
             "Scale 0 = no relation errors, 1 = the preset, 2 = doubled (`perception.noise.scale_relations`). "
             "Recall/precision: admitted `occluded` FACTs against the ground truth.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in result["rows"]:
        rec, prec = row["occluded_recall"], row["occluded_precision"]
        cells = [f"{row['scale']:g}", row["planner"], "–" if rec is None else f"{rec:.2f}",
                 "–" if prec is None else f"{prec:.2f}", *[_fmt(row[k]) for k, _ in SWEEP_METRICS]]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def sweep_plot(result: Mapping[str, Any]) -> bytes | None:
    """Decision (DA, CDA, V_plan) and execution (ASR, successful+safe) against the scale."""
    try:  # matplotlib is optional (the eval extra): without it there is no plot
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError:
        return None
    fig = Figure(figsize=(9.0, 3.6), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    panels = ((("da", "DA"), ("cda", "CDA"), ("v_plan", "V_plan")), (("asr", "ASR"), ("ss", "successful+safe")))
    titles = ("Decision", "Execution")
    for k, (metrics, title) in enumerate(zip(panels, titles, strict=True)):
        ax = fig.add_subplot(1, 2, k + 1)
        for label in result["planners"]:
            rows = sorted((r for r in result["rows"] if r["planner"] == label), key=lambda r: r["scale"])
            for key, name in metrics:
                xs = [r["scale"] for r in rows if r[key]["denominator"]]
                ys = [r[key]["rate"] for r in rows if r[key]["denominator"]]
                ax.plot(xs, ys, marker="o", label=f"{name} ({label})")
        ax.set_title(title)
        ax.set_xlabel(f"relation error scale ({result['preset']})")
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", metadata={"Software": None})
    return buf.getvalue()
