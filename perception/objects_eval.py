"""Object-level metrics: detection mAP@0.5, object-class accuracy and attribute recall (numpy).

* mAP@0.5 (Table 6 "OD"): COCO-style average precision at IoU 0.5 per class (detections
  greedily matched in score order to the unmatched GT box of the same class with the highest
  IoU; precision made monotone; 101-point interpolation), averaged over the classes that have
  ground truth. An unmatched detection on one of the image's ignore regions of its class (a COCO
  ``iscrowd`` / ``ignore`` annotation) is left out, as pycocotools does: neither hit nor false
  positive; the regions never count as misses.
* Object-class accuracy (Table 6 "OCA"): GT objects and predictions are matched one-to-one,
  class-agnostically (score order, best IoU >= 0.5); OCA is the share of matched GT objects
  whose predicted class is right. ``object_recall`` is the share of GT objects matched at all.
  With GT boxes (PredCls, SGCls) every object is matched and OCA is plain label accuracy.
* Attribute R@K / mR@K (Table 6 "Attr", Section 3.2.4): the GT attributes of an object are its
  rigidity (Eq. 17, every object) and, for a fruit with a colour, its ripeness (Eq. 16). A
  predicted object proposes its class's rigidity with score s_i and, when predicted a fruit,
  one ripeness (the likelier of ripe = P(red) and unripe = P(green) + P(yellow)) with score
  s_i * P. Candidates are ranked and the top K kept; one matches a GT attribute when the token
  and the object class agree and the boxes overlap with IoU >= 0.5. Recall is averaged over
  images, mean recall over tokens as in :mod:`perception.recall`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from agrilogic.ontology import Ontology
from perception.boxes import crowd_overlap, iou_matrix
from perception.graph import GroundTruth, Prediction, Vocab, default_vocab
from perception.recall import RecallResult


def _ap_101(tp: np.ndarray, n_gt: int) -> float:
    if n_gt == 0:
        return float("nan")
    if len(tp) == 0:
        return 0.0
    ctp = np.cumsum(tp)
    cfp = np.cumsum(1 - tp)
    rec = ctp / n_gt
    prec = ctp / np.maximum(ctp + cfp, np.finfo(float).eps)
    prec = np.maximum.accumulate(prec[::-1])[::-1]
    points = np.linspace(0.0, 1.0, 101)
    idx = np.searchsorted(rec, points, side="left")
    return float(np.mean([prec[i] if i < len(prec) else 0.0 for i in idx]))


def average_precision(gts: list[GroundTruth], preds: list[Prediction], num_classes: int,
                      iou_thresh: float = 0.5, plus_one: bool = False) -> dict[int, float]:
    """AP per class index (NaN where the class has no ground truth)."""
    out = {}
    for c in range(num_classes):
        scores, tps, n_gt = [], [], 0
        for gt, pred in zip(gts, preds, strict=True):
            g = np.flatnonzero(gt.labels == c)
            d = np.flatnonzero(pred.labels == c)
            n_gt += len(g)
            if len(d) == 0:
                continue
            d = d[np.argsort(-pred.scores[d], kind="stable")]
            iou = iou_matrix(pred.boxes[d], gt.boxes[g], plus_one) if len(g) else np.zeros((len(d), 0))
            used = np.zeros(len(g), dtype=bool)
            ignored = _on_ignore_region(gt, c, pred.boxes[d], iou_thresh, plus_one)
            for row in range(len(d)):
                cand = np.where(used, -1.0, iou[row]) if len(g) else np.zeros(0)
                best = int(np.argmax(cand)) if len(cand) else -1
                hit = best >= 0 and cand[best] >= iou_thresh
                if hit:
                    used[best] = True
                elif ignored[row]:  # on a crowd / ignore region: neither a hit nor a false positive (COCO)
                    continue
                scores.append(pred.scores[d[row]])
                tps.append(1.0 if hit else 0.0)
        order = np.argsort(-np.asarray(scores), kind="stable")
        out[c] = _ap_101(np.asarray(tps)[order] if tps else np.zeros(0), n_gt)
    return out


def _on_ignore_region(gt: GroundTruth, c: int, boxes: np.ndarray, iou_thresh: float, plus_one: bool) -> np.ndarray:
    """Per detection box of class ``c``: whether it lies on one of ``gt``'s ignore regions of that class
    (pycocotools: a crowd region by intersection over the detection's area, another by IoU)."""
    k = np.flatnonzero(gt.ignore_labels == c)
    if len(k) == 0 or len(boxes) == 0:
        return np.zeros(len(boxes), dtype=bool)
    crowd = gt.ignore_crowd[k]
    overlap = np.where(crowd[None, :], crowd_overlap(boxes, gt.ignore_boxes[k]),
                       iou_matrix(boxes, gt.ignore_boxes[k], plus_one))
    return np.asarray(overlap.max(axis=1) >= iou_thresh)


def match_objects(gt: GroundTruth, pred: Prediction, iou_thresh: float = 0.5,
                  plus_one: bool = False) -> dict[int, int]:
    """Class-agnostic one-to-one matching: GT index -> prediction index."""
    if gt.num_objects == 0 or len(pred.labels) == 0:
        return {}
    iou = iou_matrix(pred.boxes, gt.boxes, plus_one)
    used = np.zeros(gt.num_objects, dtype=bool)
    out = {}
    for d in np.argsort(-pred.scores, kind="stable"):
        cand = np.where(used, -1.0, iou[d])
        g = int(np.argmax(cand))
        if cand[g] >= iou_thresh:
            used[g] = True
            out[g] = int(d)
    return out


@dataclass(frozen=True)
class ObjectAccuracy:
    """OCA (share of matched GT objects labelled right) and object recall (share matched)."""

    accuracy: float
    recall: float
    num_objects: int


def object_accuracy(gts: list[GroundTruth], preds: list[Prediction], iou_thresh: float = 0.5,
                    plus_one: bool = False) -> ObjectAccuracy:
    right = matched = total = 0
    for gt, pred in zip(gts, preds, strict=True):
        m = match_objects(gt, pred, iou_thresh, plus_one)
        total += gt.num_objects
        matched += len(m)
        right += sum(int(gt.labels[g] == pred.labels[d]) for g, d in m.items())
    return ObjectAccuracy(right / matched if matched else 0.0, matched / total if total else 0.0, total)


def attribute_tokens(onto: Ontology | None = None) -> tuple[str, ...]:
    """The attribute vocabulary evaluated: ripeness then rigidity tokens."""
    onto = onto or Ontology.load()
    kinds = dict(onto.attribute_kinds)
    return kinds["ripeness"] + kinds["rigidity"]


def _gt_attributes(gt: GroundTruth, vocab: Vocab, onto: Ontology) -> list[tuple[int, str]]:
    out = []
    for k in range(gt.num_objects):
        cls = vocab.classes[int(gt.labels[k])]
        out.append((k, onto.rigidity(cls)))
        if gt.colours[k] >= 0:
            rip = onto.ripeness(cls, vocab.colours[int(gt.colours[k])])
            if rip is not None:
                out.append((k, rip))
    return out


def _pred_attributes(pred: Prediction, vocab: Vocab, onto: Ontology) -> list[tuple[int, str, float]]:
    out = []
    for k in range(len(pred.labels)):
        cls = vocab.classes[int(pred.labels[k])]
        s = float(pred.scores[k])
        out.append((k, onto.rigidity(cls), s))
        if pred.colour_scores is None or cls not in onto.ripeness_classes:
            continue
        by_token: dict[str, float] = {}
        for c, p in zip(vocab.colours, pred.colour_scores[k], strict=True):
            rip = onto.ripeness(cls, c)
            if rip is not None:
                by_token[rip] = by_token.get(rip, 0.0) + float(p)
        if by_token and max(by_token.values()) > 0:
            tok = max(sorted(by_token), key=lambda t: by_token[t])
            out.append((k, tok, s * by_token[tok]))
    return out


def attribute_recall(gts: list[GroundTruth], preds: list[Prediction], ks: tuple[int, ...] = (50,),
                     iou_thresh: float = 0.5, vocab: Vocab | None = None, onto: Ontology | None = None,
                     plus_one: bool = False) -> RecallResult:
    """Attr R@K and mR@K on ripeness ∪ rigidity (Section 3.2.4)."""
    vocab = vocab or default_vocab()
    onto = onto or Ontology.load()
    tokens = attribute_tokens(onto)
    rec: dict[int, list[float]] = {k: [] for k in ks}
    per: dict[int, dict[str, list[float]]] = {k: {t: [] for t in tokens} for k in ks}
    for gt, pred in zip(gts, preds, strict=True):
        g_att = _gt_attributes(gt, vocab, onto)
        if not g_att:
            continue
        p_att = sorted(_pred_attributes(pred, vocab, onto), key=lambda a: -a[2])
        iou = iou_matrix(gt.boxes, pred.boxes, plus_one)
        for k in ks:
            hit = np.zeros(len(g_att), dtype=bool)
            for d, tok, _ in p_att[:k]:
                for g, (gi, gtok) in enumerate(g_att):
                    if gtok == tok and gt.labels[gi] == pred.labels[d] and iou[gi, d] >= iou_thresh:
                        hit[g] = True
            rec[k].append(float(hit.mean()))
            for t in tokens:
                sel = [g for g, (_, gtok) in enumerate(g_att) if gtok == t]
                if sel:
                    per[k][t].append(float(hit[sel].mean()))
    recall = {k: float(np.mean(v)) if v else 0.0 for k, v in rec.items()}
    per_out: dict[int, dict[str, float | None]] = {
        k: {t: (float(np.mean(v)) if v else None) for t, v in per[k].items()} for k in ks}
    mean = {k: float(np.mean([v for v in per_out[k].values() if v is not None] or [0.0])) for k in ks}
    absent = tuple(t for t, v in per_out[ks[0]].items() if v is None)
    return RecallResult(recall, mean, per_out, len(rec[ks[0]]), absent, True)
