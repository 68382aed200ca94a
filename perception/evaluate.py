"""The standard SGG evaluation (Section 4.2, Table 6), pure numpy.

Modes (Section 3.2.3): ``predcls`` (GT boxes and labels given: Eqs. 13-14 alone), ``sgcls``
(GT boxes given, labels decoded: Eq. 11 onward), ``sgdet`` (the full cascade from Eq. 8).
The mode only decides which cells the paper marks "GT"; the numbers are computed the same
way for every mode, from what the predictions contain.

:func:`evaluate` returns an :class:`EvalReport`: relationship R@K / mR@K with and without
the graph constraint (:mod:`perception.recall`), detection mAP@0.5, object-class accuracy and
attribute R@50 / mR@50 (:mod:`perception.objects_eval`). :func:`table6` lays reports out as
the paper's Table 6, optionally beside the paper's own figures.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from agrilogic.errors import InputError
from perception.graph import GroundTruth, Prediction, Vocab, default_vocab
from perception.objects_eval import attribute_recall, average_precision, object_accuracy
from perception.recall import DEFAULT_KS, RecallAccumulator, RecallResult

MODES = ("predcls", "sgcls", "sgdet")

# Table 6 of the paper (percent): OD, OCA, Rel R@50, Rel mR@50, Attr R@50, Attr mR@50.
PAPER_TABLE6: dict[str, tuple[float | None, ...]] = {
    "predcls": (None, None, 63.5, 36.2, None, None),
    "sgcls": (None, 85.8, 44.1, 27.5, None, None),
    "sgdet": (67.8, 75.2, 35.0, 22.1, 64.0, 47.0),
}


@dataclass(frozen=True)
class EvalConfig:
    """Evaluation settings (defaults: the standard protocol).

    Attributes:
        ks: the K of R@K / mR@K.
        iou_thresh: box IoU for a match (0.5).
        plus_one: maskrcnn-benchmark's inclusive-pixel IoU (SGG-Benchmark's exact numbers).
        absent_as_zero: count predicates absent from the split as recall 0 in mR
            (SGG-Benchmark); the default leaves them out.
        attr_k: the K of attribute recall (50).
    """

    ks: tuple[int, ...] = DEFAULT_KS
    iou_thresh: float = 0.5
    plus_one: bool = False
    absent_as_zero: bool = False
    attr_k: int = 50


@dataclass(frozen=True)
class EvalReport:
    """Everything Table 6 reports for one mode, plus the details behind it (fractions in [0, 1])."""

    mode: str
    num_images: int
    relations: RecallResult
    relations_nogc: RecallResult
    detection_map50: float
    detection_ap50: dict[str, float | None]
    object_accuracy: float
    object_recall: float
    attributes: RecallResult
    config: EvalConfig

    def table6_row(self) -> tuple[float | None, ...]:
        """OD, OCA, Rel R@50, Rel mR@50, Attr R@50, Attr mR@50 in percent; None = "GT"."""
        k = 50 if 50 in self.relations.recall else self.config.ks[0]
        ka = self.config.attr_k
        od = None if self.mode != "sgdet" else 100 * self.detection_map50
        oca = None if self.mode == "predcls" else 100 * self.object_accuracy
        attr = (None, None) if self.mode != "sgdet" else (
            100 * self.attributes.recall[ka], 100 * self.attributes.mean_recall[ka])
        return (od, oca, 100 * self.relations.recall[k], 100 * self.relations.mean_recall[k], *attr)

    def to_json(self) -> dict[str, object]:
        return {
            "mode": self.mode,
            "num_images": self.num_images,
            "relations": self.relations.to_json(),
            "relations_no_graph_constraint": self.relations_nogc.to_json(),
            "detection_map50": self.detection_map50,
            "detection_ap50": self.detection_ap50,
            "object_accuracy": self.object_accuracy,
            "object_recall": self.object_recall,
            "attributes": self.attributes.to_json(),
            "table6_row": list(self.table6_row()),
            "config": {"ks": list(self.config.ks), "iou_thresh": self.config.iou_thresh,
                       "plus_one": self.config.plus_one, "absent_as_zero": self.config.absent_as_zero},
        }


def _pair_up(gts: Sequence[GroundTruth], preds: Sequence[Prediction]) -> None:
    if len(gts) != len(preds):
        raise InputError("evaluate", f"{len(gts)} ground-truth images but {len(preds)} predictions")
    for gt, pred in zip(gts, preds, strict=True):
        if gt.image_id != pred.image_id:
            raise InputError("evaluate", f"prediction {pred.image_id!r} paired with ground truth {gt.image_id!r}")


def evaluate(gts: Sequence[GroundTruth], preds: Sequence[Prediction], mode: str = "sgdet",
             config: EvalConfig | None = None, vocab: Vocab | None = None) -> EvalReport:
    """Score predictions against ground truth, image by image (same order, same ids).

    Raises:
        InputError: unknown mode, or the two lists do not pair up.
    """
    if mode not in MODES:
        raise InputError("evaluate", f"unknown mode {mode!r} (expected one of: {', '.join(MODES)})")
    config = config or EvalConfig()
    vocab = vocab or default_vocab()
    _pair_up(gts, preds)
    accs = [RecallAccumulator(vocab.predicates, config.ks, gc, config.iou_thresh, config.plus_one,
                              config.absent_as_zero) for gc in (True, False)]
    for gt, pred in zip(gts, preds, strict=True):
        for acc in accs:
            acc.add(gt, pred)
    ap = average_precision(list(gts), list(preds), len(vocab.classes), config.iou_thresh, config.plus_one)
    present = [v for v in ap.values() if not np.isnan(v)]
    oca = object_accuracy(list(gts), list(preds), config.iou_thresh, config.plus_one)
    attrs = attribute_recall(list(gts), list(preds), (config.attr_k,), config.iou_thresh, vocab,
                             plus_one=config.plus_one)
    return EvalReport(
        mode=mode,
        num_images=len(gts),
        relations=accs[0].result(),
        relations_nogc=accs[1].result(),
        detection_map50=float(np.mean(present)) if present else 0.0,
        detection_ap50={vocab.classes[c]: (None if np.isnan(v) else v) for c, v in ap.items()},
        object_accuracy=oca.accuracy,
        object_recall=oca.recall,
        attributes=attrs,
        config=config,
    )


def _cell(v: float | None) -> str:
    return "GT" if v is None else f"{v:.1f}"


def table6(reports: Sequence[EvalReport], label: str = "this model", paper: bool = True,
           baseline: Sequence[EvalReport] = ()) -> str:
    """Markdown in the layout of the paper's Table 6 (percent; "GT" where the mode gives it)."""
    head = "| Setting | Source | OD | OCA | Rel R@50 | Rel mR@50 | Attr R@50 | Attr mR@50 |"
    lines = [head, "|" + "---|" * 8]
    by_mode = {r.mode: r for r in reports}
    base = {r.mode: r for r in baseline}
    for mode in MODES:
        rows: list[tuple[str, tuple[float | None, ...]]] = []
        if mode in by_mode:
            rows.append((label, by_mode[mode].table6_row()))
        if mode in base:
            rows.append(("frequency baseline", base[mode].table6_row()))
        if paper:
            rows.append(("paper (Table 6)", PAPER_TABLE6[mode]))
        for src, row in rows:
            lines.append(f"| {mode_name(mode)} | {src} | " + " | ".join(_cell(v) for v in row) + " |")
    return "\n".join(lines)


def recall_table(reports: Sequence[EvalReport]) -> str:
    """Markdown: R@K and mR@K with and without the graph constraint, per mode."""
    ks = reports[0].config.ks if reports else DEFAULT_KS
    cols = [f"R@{k}" for k in ks] + [f"mR@{k}" for k in ks] + [f"ng-R@{k}" for k in ks]
    lines = ["| Setting | " + " | ".join(cols) + " |", "|" + "---|" * (len(cols) + 1)]
    for r in reports:
        vals = ([r.relations.recall[k] for k in ks] + [r.relations.mean_recall[k] for k in ks]
                + [r.relations_nogc.recall[k] for k in ks])
        lines.append(f"| {mode_name(r.mode)} | " + " | ".join(f"{100 * v:.1f}" for v in vals) + " |")
    return "\n".join(lines)


def mode_name(mode: str) -> str:
    return {"predcls": "PredCls", "sgcls": "SGCls", "sgdet": "SGDet"}.get(mode, mode)
