"""Scene graphs in index form: the typed boundary between the core scene format and the numbers.

The core format (:mod:`agrilogic.scene`) names things by token; the evaluator, the error model
and the network work on arrays of indices into a :class:`Vocab` taken from the ontology
(classes Omega, predicates R, colours). Index 0 is the first token of each vocabulary: there
is no background slot here (the network adds its own, see :mod:`perception.model`).

* :class:`GroundTruth`: one annotated image (boxes [px], classes, colours, relations).
* :class:`Prediction`: one predicted image, with a full predicate distribution per pair so
  that graph-constrained and unconstrained recall can both be computed.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from agrilogic.errors import InputError
from agrilogic.ontology import Ontology
from agrilogic.scene import Scene, scene_from_json


@dataclass(frozen=True)
class Vocab:
    """Classes, predicates and colours, in ontology order (index i <-> token)."""

    classes: tuple[str, ...]
    predicates: tuple[str, ...]
    colours: tuple[str, ...]

    @staticmethod
    def from_ontology(onto: Ontology | None = None) -> Vocab:
        onto = onto or Ontology.load()
        return Vocab(onto.classes, onto.relations, dict(onto.attribute_kinds)["colour"])

    def class_index(self, token: str, where: str = "class") -> int:
        return _index(self.classes, token, where, "class")

    def predicate_index(self, token: str, where: str = "predicate") -> int:
        return _index(self.predicates, token, where, "predicate")

    def colour_index(self, token: str, where: str = "colour") -> int:
        return _index(self.colours, token, where, "colour")


def _index(vocab: tuple[str, ...], token: str, where: str, kind: str) -> int:
    try:
        return vocab.index(token)
    except ValueError:
        raise InputError(where, f"unknown {kind} {token!r} (expected one of: {', '.join(vocab)})") from None


@lru_cache(maxsize=1)
def default_vocab() -> Vocab:
    """The packaged ontology's vocabulary."""
    return Vocab.from_ontology()


def _boxes(raw: object, n: int) -> np.ndarray:
    arr = np.asarray(raw, dtype=np.float64).reshape(n, 4) if n else np.zeros((0, 4))
    return arr


def _frozen_array(arr: np.ndarray) -> np.ndarray:
    arr = np.ascontiguousarray(arr)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class GroundTruth:
    """One annotated image in index form (arrays are read-only).

    Attributes:
        image_id: the scene id.
        boxes: (N, 4) [x1, y1, x2, y2] in pixels.
        labels: (N,) class indices.
        colours: (N,) colour indices, -1 where the object has none.
        relations: (M, 3) rows [subject index, object index, predicate index] (subject-centric).
        object_ids: the scene's object ids, row by row.
        image: the image path, when known.
        ignore_boxes: (K, 4) ignore regions (a COCO ``iscrowd`` / ``ignore`` annotation): a
            detection on one is neither a hit nor a false positive, and none is a miss.
        ignore_labels: (K,) their class indices.
        ignore_crowd: (K,) whether each is a crowd region (overlap = intersection / detection area).
    """

    image_id: str
    boxes: np.ndarray
    labels: np.ndarray
    colours: np.ndarray
    relations: np.ndarray
    object_ids: tuple[int, ...] = ()
    image: str | None = None
    ignore_boxes: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    ignore_labels: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    ignore_crowd: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))

    def __post_init__(self) -> None:
        n = len(self.labels)
        object.__setattr__(self, "boxes", _frozen_array(_boxes(self.boxes, n)))
        object.__setattr__(self, "labels", _frozen_array(np.asarray(self.labels, dtype=np.int64).reshape(n)))
        object.__setattr__(self, "colours", _frozen_array(np.asarray(self.colours, dtype=np.int64).reshape(n)))
        rels = np.asarray(self.relations, dtype=np.int64).reshape(-1, 3)
        object.__setattr__(self, "relations", _frozen_array(rels))
        k = len(self.ignore_labels)
        object.__setattr__(self, "ignore_boxes", _frozen_array(_boxes(self.ignore_boxes, k)))
        object.__setattr__(self, "ignore_labels", _frozen_array(np.asarray(self.ignore_labels, dtype=np.int64)))
        object.__setattr__(self, "ignore_crowd", _frozen_array(np.asarray(self.ignore_crowd, dtype=bool).reshape(k)))
        if not self.object_ids:
            object.__setattr__(self, "object_ids", tuple(range(n)))
        if len(self.object_ids) != n:
            raise InputError(self.image_id, f"{len(self.object_ids)} object ids for {n} objects")
        if len(rels) and (rels[:, :2].min() < 0 or rels[:, :2].max() >= n):
            raise InputError(self.image_id, "a relation refers to an object index out of range")

    @property
    def num_objects(self) -> int:
        return len(self.labels)


@dataclass(frozen=True)
class Prediction:
    """One predicted image in index form (arrays are read-only).

    Attributes:
        image_id: the scene id it predicts.
        boxes: (N, 4) [x1, y1, x2, y2] in pixels.
        labels: (N,) class indices.
        scores: (N,) object scores s_i^obj in [0, 1].
        rel_pairs: (P, 2) ordered pairs [subject index, object index].
        rel_scores: (P, |R|) P(r | v_i, v_j) for every predicate, background excluded.
        colour_scores: (N, |colours|) colour probabilities, or None when not predicted.
    """

    image_id: str
    boxes: np.ndarray
    labels: np.ndarray
    scores: np.ndarray
    rel_pairs: np.ndarray
    rel_scores: np.ndarray
    colour_scores: np.ndarray | None = None
    extras: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.labels)
        object.__setattr__(self, "boxes", _frozen_array(_boxes(self.boxes, n)))
        object.__setattr__(self, "labels", _frozen_array(np.asarray(self.labels, dtype=np.int64).reshape(n)))
        object.__setattr__(self, "scores", _frozen_array(np.asarray(self.scores, dtype=np.float64).reshape(n)))
        pairs = np.asarray(self.rel_pairs, dtype=np.int64).reshape(-1, 2)
        scores = np.asarray(self.rel_scores, dtype=np.float64)
        if len(pairs):
            scores = scores.reshape(len(pairs), -1)
        else:
            scores = np.zeros((0, scores.shape[-1] if scores.ndim == 2 else 0))
        object.__setattr__(self, "rel_pairs", _frozen_array(pairs))
        object.__setattr__(self, "rel_scores", _frozen_array(scores))
        if self.colour_scores is not None:
            col = np.asarray(self.colour_scores, dtype=np.float64)
            # nothing detected: (0, C) or a flat empty array, never a reshape of an empty array to (0, -1)
            col = col.reshape(n, -1) if n else np.zeros((0, col.shape[-1] if col.ndim == 2 else 0))
            object.__setattr__(self, "colour_scores", _frozen_array(col))
        if len(pairs) and (pairs.min() < 0 or pairs.max() >= n):
            raise InputError(self.image_id, "a predicted pair refers to an object index out of range")


def ground_truth(scene: Scene | Mapping[str, object], vocab: Vocab | None = None) -> GroundTruth:
    """A checked core scene (or its raw JSON) as a :class:`GroundTruth`."""
    vocab = vocab or default_vocab()
    if not isinstance(scene, Scene):
        scene = scene_from_json(dict(scene), str(scene.get("scene_id", "<scene>")))
    index = {o.id: k for k, o in enumerate(scene.objects)}
    colours = []
    for o in scene.objects:
        col = [a for a in o.attributes if a in vocab.colours]
        colours.append(vocab.colours.index(col[0]) if col else -1)
    rels = [[index[r.subject], index[r.object], vocab.predicate_index(r.predicate)] for r in scene.relations]
    image = scene.extras.get("image")
    regions = _ignore_regions(scene.extras.get("ignore_regions", []), scene.scene_id, vocab)
    return GroundTruth(
        image_id=scene.scene_id,
        boxes=np.asarray([o.bbox_px for o in scene.objects], dtype=np.float64).reshape(-1, 4),
        labels=np.asarray([vocab.class_index(o.cls) for o in scene.objects], dtype=np.int64),
        colours=np.asarray(colours, dtype=np.int64),
        relations=np.asarray(rels, dtype=np.int64).reshape(-1, 3),
        object_ids=tuple(o.id for o in scene.objects),
        image=str(image) if image is not None else None,
        ignore_boxes=np.asarray([r[1] for r in regions], dtype=np.float64).reshape(-1, 4),
        ignore_labels=np.asarray([r[0] for r in regions], dtype=np.int64),
        ignore_crowd=np.asarray([r[2] for r in regions], dtype=bool),
    )


def _ignore_regions(raw: object, where: str, vocab: Vocab) -> list[tuple[int, list[float], bool]]:
    """A scene's ``ignore_regions`` (:func:`perception.data.coco.read_coco`) as (class, box, crowd)."""
    if not isinstance(raw, list):
        raise InputError(where, "ignore_regions must be a list")
    out = []
    for k, r in enumerate(raw):
        box = r.get("bbox") if isinstance(r, dict) else None
        if not (isinstance(box, list) and len(box) == 4 and all(
                isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v) for v in box)
                and isinstance(r.get("class"), str) and isinstance(r.get("crowd", False), bool)):
            raise InputError(f"{where}: ignore_regions[{k}]", 'expected {"class": CLASS, "bbox": [x1, y1, x2, y2], '
                                                              '"crowd": true|false}')
        out.append((vocab.class_index(r["class"], f"{where}: ignore_regions[{k}]"), [float(v) for v in box],
                    bool(r.get("crowd", False))))
    return out


def prediction_from_scene(scene: Scene | Mapping[str, object], vocab: Vocab | None = None) -> Prediction:
    """A core scene read as a prediction: one predicate per relation, colours one-hot."""
    vocab = vocab or default_vocab()
    if not isinstance(scene, Scene):
        scene = scene_from_json(dict(scene), str(scene.get("scene_id", "<scene>")))
    index = {o.id: k for k, o in enumerate(scene.objects)}
    n_r = len(vocab.predicates)
    pairs, scores = [], []
    for r in scene.relations:
        row = np.zeros(n_r)
        row[vocab.predicate_index(r.predicate)] = r.score
        pairs.append([index[r.subject], index[r.object]])
        scores.append(row)
    colour = np.zeros((len(scene.objects), len(vocab.colours)))
    for k, o in enumerate(scene.objects):
        for a in o.attributes:
            if a in vocab.colours:
                colour[k, vocab.colours.index(a)] = 1.0
    return Prediction(
        image_id=scene.scene_id,
        boxes=np.asarray([o.bbox_px for o in scene.objects], dtype=np.float64).reshape(-1, 4),
        labels=np.asarray([vocab.class_index(o.cls) for o in scene.objects], dtype=np.int64),
        scores=np.asarray([o.score for o in scene.objects], dtype=np.float64),
        rel_pairs=np.asarray(pairs, dtype=np.int64).reshape(-1, 2),
        rel_scores=np.asarray(scores).reshape(-1, n_r),
        colour_scores=colour,
    )


def scene_json(
    pred: Prediction,
    vocab: Vocab | None = None,
    image: str | None = None,
    object_ids: tuple[int, ...] | None = None,
    min_rel_score: float = 0.0,
) -> dict[str, object]:
    """A prediction as a raw core scene (before the gates): one predicate per pair, the argmax.

    Colour is the argmax of ``colour_scores`` and is given to fruit only (Eq. 16 applies to
    fruit); rigidity is never written (Eq. 17 derives it downstream).
    """
    vocab = vocab or default_vocab()
    ids = object_ids or tuple(range(pred.labels.shape[0]))
    objects = []
    for k in range(len(pred.labels)):
        cls = vocab.classes[int(pred.labels[k])]
        attrs: list[str] = []
        if pred.colour_scores is not None and cls == "fruit" and pred.colour_scores[k].sum() > 0:
            attrs = [vocab.colours[int(np.argmax(pred.colour_scores[k]))]]
        box = [max(0.0, round(float(v), 2)) for v in pred.boxes[k]]
        box[2], box[3] = max(box[2], box[0] + 0.01), max(box[3], box[1] + 0.01)  # the core needs x2 > x1
        objects.append({"id": int(ids[k]), "class": cls, "bbox": box,
                        "score": round(float(np.clip(pred.scores[k], 0.0, 1.0)), 6), "attributes": attrs})
    merged = merge_pairs(pred.rel_pairs, pred.rel_scores)
    relations = []
    for (s, o), row in zip(*merged, strict=True):
        if s == o or row.size == 0:
            continue
        p = int(np.argmax(row))
        if row[p] <= min_rel_score:
            continue
        relations.append({"subject": int(ids[s]), "predicate": vocab.predicates[p], "object": int(ids[o]),
                          "score": round(float(np.clip(row[p], 0.0, 1.0)), 6)})
    out: dict[str, object] = {"scene_id": pred.image_id}
    if image is not None:
        out["image"] = image
    out["objects"] = objects
    out["relations"] = relations
    return out


def merge_pairs(pairs: np.ndarray, scores: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Collapse repeated ordered pairs into one row each (element-wise max of their scores)."""
    if len(pairs) == 0:
        return pairs.reshape(0, 2), scores.reshape(0, scores.shape[1] if scores.ndim == 2 else 0)
    uniq, inverse = np.unique(pairs, axis=0, return_inverse=True)
    merged = np.full((len(uniq), scores.shape[1]), -np.inf)
    np.maximum.at(merged, inverse.reshape(-1), scores)
    return uniq, merged
