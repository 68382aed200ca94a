"""Fit an :class:`~perception.noise.ErrorModel` to a model's measured errors.

Given ground-truth scenes and the scenes a model predicted for them (both in the core
format, the predictions after the gates), every rate of the error model is measured:
objects are matched one-to-one, class-agnostically (IoU >= 0.5, score order); misses,
confusions, box offsets and false objects are counted on that matching; relations are
compared pair by pair through it. Feeding the fitted model to :func:`perception.noise.perturb`
reproduces the trained network's error profile on any ground truth.
"""

from __future__ import annotations

from collections import Counter, defaultdict
from collections.abc import Sequence

import numpy as np

from agrilogic.errors import InputError
from agrilogic.scene import Scene
from perception.graph import ground_truth, prediction_from_scene
from perception.noise import ErrorModel, _ro
from perception.objects_eval import match_objects


def _rates(counts: dict[str, Counter[str]], totals: Counter[str]) -> dict[str, dict[str, float]]:
    return {t: {o: n / totals[t] for o, n in sorted(row.items()) if o != t} for t, row in sorted(counts.items())
            if totals[t]}


def fit_error_model(gts: Sequence[Scene], preds: Sequence[Scene], iou_thresh: float = 0.5) -> ErrorModel:
    """Measure every rate of the error model from paired GT / predicted scenes.

    Raises:
        InputError: the lists do not pair up by scene id.
    """
    if len(gts) != len(preds) or any(g.scene_id != p.scene_id for g, p in zip(gts, preds, strict=False)):
        raise InputError("fit_error_model", "ground-truth and predicted scenes must pair up by scene_id")
    n_cls: Counter[str] = Counter()
    missed: Counter[str] = Counter()
    lab: dict[str, Counter[str]] = defaultdict(Counter)
    col: dict[str, Counter[str]] = defaultdict(Counter)
    n_col: Counter[str] = Counter()
    n_lab: Counter[str] = Counter()
    offsets: list[np.ndarray] = []
    false_cls: Counter[str] = Counter()
    n_rel: Counter[str] = Counter()
    rel_missed: Counter[str] = Counter()
    rel_conf: dict[str, Counter[str]] = defaultdict(Counter)
    fp: Counter[str] = Counter()
    n_pairs = 0
    tp_obj: list[float] = []
    fp_obj: list[float] = []
    tp_rel: list[float] = []
    fp_rel: list[float] = []
    for g_scene, p_scene in zip(gts, preds, strict=True):
        gt, pr = ground_truth(g_scene), prediction_from_scene(p_scene)
        match = match_objects(gt, pr, iou_thresh)
        g_obj, p_obj = g_scene.objects, p_scene.objects
        for gi, o in enumerate(g_obj):
            n_cls[o.cls] += 1
            if gi not in match:
                missed[o.cls] += 1
                continue
            p = p_obj[match[gi]]
            n_lab[o.cls] += 1
            lab[o.cls][p.cls] += 1
            (tp_obj if p.cls == o.cls else fp_obj).append(p.score)
            w, h = o.bbox_px[2] - o.bbox_px[0], o.bbox_px[3] - o.bbox_px[1]
            offsets.append((np.array(p.bbox_px) - np.array(o.bbox_px)) / np.array([w, h, w, h]))
            g_col = [a for a in o.attributes if a in ("red", "green", "yellow")]
            p_col = [a for a in p.attributes if a in ("red", "green", "yellow")]
            if g_col and p_col:
                n_col[g_col[0]] += 1
                col[g_col[0]][p_col[0]] += 1
        matched_preds = {d: g_obj[gi].id for gi, d in match.items()}
        for d, p in enumerate(p_obj):
            if d not in matched_preds:
                false_cls[p.cls] += 1
                fp_obj.append(p.score)
        to_gt = {p_obj[d].id: gid for d, gid in matched_preds.items()}
        predicted: dict[tuple[int | None, int | None], set[str]] = defaultdict(set)
        for r in p_scene.relations:
            predicted[(to_gt.get(r.subject), to_gt.get(r.object))].add(r.predicate)
        gt_rels = {(r.subject, r.predicate, r.object) for r in g_scene.relations}
        for r in g_scene.relations:
            if r.subject not in to_gt.values() or r.object not in to_gt.values():
                continue
            n_rel[r.predicate] += 1
            said = predicted.get((r.subject, r.object), set())
            other = said - {p for s, p, o in gt_rels if (s, o) == (r.subject, r.object)}
            if r.predicate in said:
                rel_conf[r.predicate][r.predicate] += 1
            elif other:  # said something the GT does not say about this pair
                rel_conf[r.predicate][sorted(other)[0]] += 1
            else:
                rel_missed[r.predicate] += 1
        n_pairs += len(p_obj) * (len(p_obj) - 1)
        for r in p_scene.relations:
            key = (to_gt.get(r.subject), r.predicate, to_gt.get(r.object))
            if key in gt_rels:
                tp_rel.append(r.score)
            else:
                fp[r.predicate] += 1
                fp_rel.append(r.score)
    offs = np.concatenate(offsets) if offsets else np.zeros(1)
    total_false = sum(false_cls.values())
    conf = {p: {o: n / n_rel[p] for o, n in row.items() if o != p} for p, row in rel_conf.items() if n_rel[p]}
    return ErrorModel(
        object_miss=_ro({c: missed[c] / n for c, n in n_cls.items()}),
        label_confusion=_ro({k: _ro(v) for k, v in _rates(lab, n_lab).items()}),
        colour_confusion=_ro({k: _ro(v) for k, v in _rates(col, n_col).items()}),
        box_noise=float(np.std(offs)),
        false_objects=total_false / max(len(gts), 1),
        false_object_classes=_ro({c: n / total_false for c, n in false_cls.items()} if total_false
                                 else {"leaf": 1.0}),
        relation_miss=_ro({p: rel_missed[p] / n for p, n in n_rel.items()}),
        predicate_confusion=_ro({k: _ro(v) for k, v in conf.items()}),
        relation_fp=_ro({p: n / n_pairs for p, n in fp.items()} if n_pairs else {}),
        object_score_tp=float(np.mean(tp_obj)) if tp_obj else 1.0,
        object_score_fp=float(np.mean(fp_obj)) if fp_obj else 0.5,
        relation_score_tp=float(np.mean(tp_rel)) if tp_rel else 1.0,
        relation_score_fp=float(np.mean(fp_rel)) if fp_rel else 0.5,
    )
