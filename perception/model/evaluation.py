"""Running a trained model over a dataset split and scoring it (Table 6, the frequency baseline, COCO sets).

* :func:`evaluate_model`: PredCls / SGCls / SGDet reports on the samples, plus the
  frequency-only baseline (predicate = argmax of the training split's bias) on the same
  objects: the GT objects in PredCls, the GT boxes with the model's labels and scores in
  SGCls, the model's detections in SGDet.
* :func:`evaluate_coco`: fruit mAP@0.5 and colour accuracy on any COCO-format fruit set
  (the Laboro class mapping by default): AP over the ``fruit`` class, and among GT fruits
  matched by a predicted fruit (IoU >= 0.5), the share whose colour is right.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from perception.data.scenes import Sample
from perception.evaluate import EvalConfig, EvalReport, evaluate
from perception.graph import GroundTruth, Prediction, default_vocab
from perception.model.freq_bias import frequency_baseline
from perception.model.predict import Predictor, as_prediction
from perception.model.tensors import load_image, sample_tensors
from perception.objects_eval import average_precision, match_objects


@dataclass(frozen=True)
class ModelEvaluation:
    reports: tuple[EvalReport, ...]
    baseline: tuple[EvalReport, ...]
    ceiling: EvalReport | None = None

    def to_json(self) -> dict[str, object]:
        out: dict[str, object] = {"model": {r.mode: r.to_json() for r in self.reports},
               "frequency_baseline": {r.mode: r.to_json() for r in self.baseline}}
        if self.ceiling is not None:
            out["ceiling"] = self.ceiling.to_json()
        return out


def ground_truth_as_prediction(gt: GroundTruth, num_predicates: int, num_colours: int) -> Prediction:
    """The ground truth scored as if a model had predicted it: every object at score 1, every
    related pair with probability 1 on each of its predicates. Scored against itself it gives
    the ceiling of R@K on dense graphs (a pair with two predicates keeps one under the graph
    constraint, and an image with more than K relations cannot reach 100 at K)."""
    rel = np.asarray(gt.relations, dtype=np.int64).reshape(-1, 3)
    pairs = sorted({(int(s), int(o)) for s, o, _ in rel})
    index = {p: k for k, p in enumerate(pairs)}
    scores = np.zeros((len(pairs), num_predicates))
    for s, o, r in rel:
        scores[index[(int(s), int(o))], int(r)] = 1.0
    colours = np.zeros((len(gt.labels), num_colours))
    for k, c in enumerate(gt.colours):
        if c >= 0:
            colours[k, int(c)] = 1.0
    return Prediction(gt.image_id, np.asarray(gt.boxes), np.asarray(gt.labels), np.ones(len(gt.labels)),
                      np.asarray(pairs, dtype=np.int64).reshape(-1, 2), scores, colours)


def evaluate_model(predictor: Predictor, samples: Sequence[Sample],
                   modes: Sequence[str] = ("predcls", "sgcls", "sgdet"), bias: np.ndarray | None = None,
                   config: EvalConfig | None = None, progress: bool = False) -> ModelEvaluation:
    """Score the model (and, given ``bias``, the frequency baseline) under each mode."""
    vocab = default_vocab()
    gts: list[GroundTruth] = []
    preds: dict[str, list[Prediction]] = {m: [] for m in modes}
    base: dict[str, list[Prediction]] = {m: [] for m in modes}
    for sample in tqdm(samples, disable=not progress, desc="evaluate", unit="image"):
        image, tgt, gt = sample_tensors(sample, vocab)
        gts.append(gt)
        for mode in modes:
            pred = predictor.evaluate_sample(image, tgt, mode, gt.image_id)
            preds[mode].append(pred)
            if bias is not None:  # the baseline sees the objects the model saw (GT ones in PredCls)
                src = gt if mode == "predcls" else pred
                scores = None if mode == "predcls" else np.asarray(pred.scores)
                base[mode].append(frequency_baseline(bias, gt.image_id, np.asarray(src.boxes), np.asarray(src.labels),
                                                     scores))
    reports = tuple(evaluate(gts, preds[m], m, config) for m in modes)
    baseline = tuple(evaluate(gts, base[m], m, config) for m in modes) if bias is not None else ()
    perfect = [ground_truth_as_prediction(g, len(vocab.predicates), len(vocab.colours)) for g in gts]
    return ModelEvaluation(reports, baseline, evaluate(gts, perfect, "sgdet", config))


@dataclass(frozen=True)
class CocoEvaluation:
    """Fruit detection and colour on a COCO-format set (fractions in [0, 1])."""

    num_images: int
    num_fruits: int
    map50: float
    colour_accuracy: float
    matched_fruits: int
    colour_confusion: dict[str, dict[str, int]]

    def to_json(self) -> dict[str, object]:
        return {"mAP50": self.map50, "num_images": self.num_images, "num_fruits": self.num_fruits,
                "fruit_map50": self.map50,
                "colour_accuracy": self.colour_accuracy, "matched_fruits": self.matched_fruits,
                "colour_confusion": self.colour_confusion}


def evaluate_coco(predictor: Predictor, samples: Sequence[Sample], progress: bool = False) -> CocoEvaluation:
    """Fruit mAP@0.5 and colour accuracy of SGDet predictions on fruit-only ground truth."""
    vocab = default_vocab()
    fruit = vocab.class_index("fruit")
    gts, preds = [], []
    right = matched = 0
    confusion: dict[str, dict[str, int]] = {c: dict.fromkeys(vocab.colours, 0) for c in vocab.colours}
    for sample in tqdm(samples, disable=not progress, desc="eval-coco", unit="image"):
        _, _, gt = sample_tensors(sample, vocab)
        pred = as_prediction(predictor.raw(load_image(sample.image), "sgdet"), gt.image_id)
        keep = np.flatnonzero(pred.labels == fruit)
        pred = Prediction(pred.image_id, pred.boxes[keep], pred.labels[keep], pred.scores[keep],
                          np.zeros((0, 2)), np.zeros((0, len(vocab.predicates))),
                          None if pred.colour_scores is None else pred.colour_scores[keep])
        gts.append(gt)
        preds.append(pred)
        for g, d in match_objects(gt, pred).items():
            if gt.colours[g] < 0 or pred.colour_scores is None:
                continue
            said = int(np.argmax(pred.colour_scores[d]))
            matched += 1
            right += int(said == gt.colours[g])
            confusion[vocab.colours[int(gt.colours[g])]][vocab.colours[said]] += 1
    ap = average_precision(gts, preds, len(vocab.classes))[fruit]
    return CocoEvaluation(len(gts), sum(int(np.sum(g.labels == fruit)) for g in gts),
                          0.0 if np.isnan(ap) else float(ap), right / matched if matched else 0.0, matched, confusion)


def image_paths(images: str | Path) -> list[Path]:
    p = Path(images)
    return sorted(q for q in p.iterdir() if q.suffix.lower() in (".jpg", ".jpeg", ".png")) if p.is_dir() else [p]
