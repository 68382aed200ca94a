"""The class-pair frequency bias beta_{omega_i, omega_j} of Eq. (14), from the training split (numpy).

As in Neural Motifs / SGG-Benchmark (``get_counts(must_overlap=True)``): for every training
image, each GT relation <i, r, j> adds one to counts[omega_i, omega_j, r + 1]; every ordered
pair of distinct objects with no GT relation whose boxes overlap (IoU > 0) adds one to the
background slot counts[omega_i, omega_j, 0]. The bias is log(counts / counts.sum(-1) + eps)
with eps = 1e-3, so a class pair never seen gets log(eps) for every predicate.

:func:`frequency_baseline` is the "frequency-only" model: P(r | v_i, v_j) = softmax(beta)
restricted to R, for every ordered pair; with argmax it predicts the most frequent predicate
of the class pair.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from perception.boxes import iou_matrix
from perception.graph import GroundTruth, Prediction

EPS = 1e-3


def predicate_counts(gts: Iterable[GroundTruth], num_classes: int, num_predicates: int,
                     must_overlap: bool = True) -> np.ndarray:
    """Counts (C, C, |R| + 1); slot 0 is no-relation (background)."""
    counts = np.zeros((num_classes, num_classes, num_predicates + 1), dtype=np.float64)
    for gt in gts:
        related = set()
        for s, o, p in gt.relations:
            counts[gt.labels[s], gt.labels[o], p + 1] += 1
            related.add((int(s), int(o)))
        n = gt.num_objects
        if n < 2:
            continue
        overlap = iou_matrix(gt.boxes, gt.boxes) > 0 if must_overlap else np.ones((n, n), dtype=bool)
        for i in range(n):
            for j in range(n):
                if i != j and overlap[i, j] and (i, j) not in related:
                    counts[gt.labels[i], gt.labels[j], 0] += 1
    return counts


def log_frequency(counts: np.ndarray, eps: float = EPS) -> np.ndarray:
    """beta = log(normalised counts + eps), shape (C, C, |R| + 1)."""
    total = counts.sum(axis=-1, keepdims=True)
    with np.errstate(divide="ignore", invalid="ignore"):
        dist = np.where(total > 0, counts / np.where(total > 0, total, 1.0), 0.0)
    out: np.ndarray = np.log(dist + eps)
    return out


def frequency_bias(gts: Iterable[GroundTruth], num_classes: int, num_predicates: int) -> np.ndarray:
    out: np.ndarray = log_frequency(predicate_counts(gts, num_classes, num_predicates))
    return out


def _softmax(x: np.ndarray) -> np.ndarray:
    e = np.exp(x - x.max(axis=-1, keepdims=True))
    out: np.ndarray = e / e.sum(axis=-1, keepdims=True)
    return out


def frequency_baseline(bias: np.ndarray, image_id: str, boxes: np.ndarray, labels: np.ndarray,
                       scores: np.ndarray | None = None) -> Prediction:
    """The frequency-only prediction on given objects (GT ones for PredCls, detections for SGDet)."""
    labels = np.asarray(labels, dtype=np.int64)
    n = len(labels)
    ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    keep = ii != jj
    pairs = np.column_stack([ii[keep], jj[keep]])
    post = _softmax(bias[labels[pairs[:, 0]], labels[pairs[:, 1]]]) if len(pairs) else np.zeros((0, bias.shape[-1]))
    return Prediction(image_id, boxes, labels, np.ones(n) if scores is None else scores, pairs, post[:, 1:])
