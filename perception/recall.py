"""Triplet recall R@K and mean recall mR@K, the standard SGG protocol (numpy only).

A predicted triplet <s, p, o> matches a ground-truth triplet when the subject class, the
predicate and the object class agree and both the subject and the object boxes overlap
their ground-truth boxes with IoU >= ``iou_thresh`` (Neural Motifs / SGG-Benchmark).

* Graph constraint on: each ordered pair contributes one triplet, its best predicate
  (Eq. 20), scored s_ij = s_i * s_j * max_r P(r | v_i, v_j) (Eq. 15).
* Graph constraint off: every (pair, predicate) is a candidate, scored s_i * s_j * P(r).

Candidates are ranked by score (ties keep input order) and the top K kept. Per image,
R@K = matched GT triplets / GT triplets; R@K of a split is the mean over the images that
have ground-truth relations (others are skipped). mR@K: per image and predicate p present
in that image, the recall of the p-triplets; averaged over the images containing p, then
over the predicate classes. A predicate with no test triplet at all has no recall: by
default it is left out of the mean (and reported as ``None``); ``absent_as_zero=True``
counts it as 0 and divides by |R|, which is what SGG-Benchmark's ``SGMeanRecall`` does.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from perception.boxes import iou_matrix
from perception.graph import GroundTruth, Prediction, merge_pairs

DEFAULT_KS = (20, 50, 100)


def ranked_triplets(pred: Prediction, graph_constraint: bool = True,
                    top: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Candidate triplets [s, o, p] of one prediction, best first, and their scores."""
    pairs, rel = merge_pairs(pred.rel_pairs, pred.rel_scores)
    keep = pairs[:, 0] != pairs[:, 1] if len(pairs) else np.zeros(0, dtype=bool)
    pairs, rel = pairs[keep], rel[keep]
    if len(pairs) == 0 or rel.shape[1] == 0:
        return np.zeros((0, 3), dtype=np.int64), np.zeros(0)
    obj = pred.scores[pairs[:, 0]] * pred.scores[pairs[:, 1]]
    if graph_constraint:
        best = np.argmax(rel, axis=1)
        trip = np.column_stack([pairs, best])
        score = obj * rel[np.arange(len(rel)), best]
    else:
        n_r = rel.shape[1]
        trip = np.column_stack([np.repeat(pairs, n_r, axis=0), np.tile(np.arange(n_r), len(pairs))])
        score = (obj[:, None] * rel).reshape(-1)
    order = np.argsort(-score, kind="stable")
    if top is not None:
        order = order[:top]
    return trip[order].astype(np.int64), score[order]


def match_triplets(gt: GroundTruth, pred: Prediction, triplets: np.ndarray,
                   iou_thresh: float = 0.5, plus_one: bool = False) -> list[np.ndarray]:
    """For each predicted triplet [s, o, p], the indices of the GT relations it matches."""
    if len(triplets) == 0 or len(gt.relations) == 0:
        return [np.zeros(0, dtype=np.int64) for _ in range(len(triplets))]
    g_s, g_o, g_p = gt.relations[:, 0], gt.relations[:, 1], gt.relations[:, 2]
    p_s, p_o, p_p = triplets[:, 0], triplets[:, 1], triplets[:, 2]
    same = (
        (gt.labels[g_s][:, None] == pred.labels[p_s][None, :])
        & (gt.labels[g_o][:, None] == pred.labels[p_o][None, :])
        & (g_p[:, None] == p_p[None, :])
    )
    iou = iou_matrix(gt.boxes, pred.boxes, plus_one=plus_one)
    ok = same & (iou[g_s][:, p_s] >= iou_thresh) & (iou[g_o][:, p_o] >= iou_thresh)
    return [np.flatnonzero(ok[:, t]) for t in range(len(triplets))]


@dataclass(frozen=True)
class RecallResult:
    """R@K and mR@K of a split, in [0, 1].

    Attributes:
        recall: K -> R@K.
        mean_recall: K -> mR@K.
        per_predicate: K -> predicate -> recall (None: the predicate has no GT triplet).
        num_images: images with ground-truth relations (the images averaged over).
        absent: predicates with no ground-truth triplet in the split.
        graph_constraint: whether one predicate per pair was allowed.
    """

    recall: dict[int, float]
    mean_recall: dict[int, float]
    per_predicate: dict[int, dict[str, float | None]]
    num_images: int
    absent: tuple[str, ...]
    graph_constraint: bool = True

    def to_json(self) -> dict[str, object]:
        return {
            "graph_constraint": self.graph_constraint,
            "num_images": self.num_images,
            "recall": {str(k): v for k, v in self.recall.items()},
            "mean_recall": {str(k): v for k, v in self.mean_recall.items()},
            "per_predicate": {str(k): v for k, v in self.per_predicate.items()},
            "absent": list(self.absent),
        }


@dataclass
class RecallAccumulator:
    """Collects per-image recalls; :meth:`result` averages them (build, then solve)."""

    predicates: tuple[str, ...]
    ks: tuple[int, ...] = DEFAULT_KS
    graph_constraint: bool = True
    iou_thresh: float = 0.5
    plus_one: bool = False
    absent_as_zero: bool = False
    _recall: dict[int, list[float]] = field(default_factory=dict)
    _per_pred: dict[int, list[list[float]]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._recall = {k: [] for k in self.ks}
        self._per_pred = {k: [[] for _ in self.predicates] for k in self.ks}

    def add(self, gt: GroundTruth, pred: Prediction) -> dict[int, float] | None:
        """Score one image; returns its R@K, or None when it has no GT relation (skipped)."""
        if len(gt.relations) == 0:
            return None
        trip, _ = ranked_triplets(pred, self.graph_constraint, top=max(self.ks))
        matches = match_triplets(gt, pred, trip, self.iou_thresh, self.plus_one)
        out = {}
        for k in self.ks:
            hit = np.unique(np.concatenate(matches[:k])) if matches[:k] else np.zeros(0, np.int64)
            out[k] = len(hit) / len(gt.relations)
            self._recall[k].append(out[k])
            hit_pred = gt.relations[hit, 2] if len(hit) else np.zeros(0, np.int64)
            for p in np.unique(gt.relations[:, 2]):
                n_p = int(np.sum(gt.relations[:, 2] == p))
                self._per_pred[k][int(p)].append(float(np.sum(hit_pred == p)) / n_p)
        return out

    def result(self) -> RecallResult:
        recall, mean, per = {}, {}, {}
        absent: tuple[str, ...] = ()
        for k in self.ks:
            recall[k] = float(np.mean(self._recall[k])) if self._recall[k] else 0.0
            per_k: dict[str, float | None] = {}
            for name, vals in zip(self.predicates, self._per_pred[k], strict=True):
                per_k[name] = float(np.mean(vals)) if vals else None
            per[k] = per_k
            present = [v for v in per_k.values() if v is not None]
            absent = tuple(n for n, v in per_k.items() if v is None)
            if self.absent_as_zero:
                mean[k] = float(sum(present) / len(self.predicates)) if self.predicates else 0.0
            else:
                mean[k] = float(np.mean(present)) if present else 0.0
        return RecallResult(recall, mean, per, len(self._recall[self.ks[0]]), absent, self.graph_constraint)
