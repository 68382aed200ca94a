"""The perception error model: ground-truth scenes -> imperfect scene graphs, seeded.

For controlled experiments (how do decisions degrade as relation quality drops?) without a
trained network. Applied to a ground-truth scene in the core format, in this order:

1. Objects: each GT object is missed with probability ``object_miss[class]``; a kept one may
   change class (``label_confusion[true][predicted]``), gets box noise (each edge moves by a
   normal draw of ``box_noise`` x the box's width or height) and, if it ends up a fruit, a
   colour drawn from ``colour_confusion[true colour]`` (a non-fruit turned fruit gets a
   uniformly random colour). ``false_objects`` spurious objects per image (Poisson mean) are
   added, shaped like random GT boxes shifted by up to one box size, of a class drawn from
   ``false_object_classes``.
2. Relations: each GT relation whose two ends survived is missed with probability
   ``relation_miss[predicate]``, else may change predicate (``predicate_confusion``). Every
   ordered pair of kept objects without that predicate gets a false ``<i, p, j>`` with
   probability ``relation_fp[p]``.
3. Scores (calibration): true objects/relations draw their score from a Beta with mean
   ``*_score_tp``, false ones from a Beta with mean ``*_score_fp``; ``score_concentration``
   (a + b) sets the spread. Equal means make scores uninformative; far apart, well separated.

Object ids of surviving GT objects are kept (so errors can be traced); false objects get ids
above the largest GT id. The output is a raw core scene; :func:`perturb_scene` checks it with
:func:`agrilogic.scene.scene_from_json`. Presets are in :data:`PRESETS` (see docs/perception.md).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any, TypeVar

import numpy as np

from agrilogic.errors import InputError
from agrilogic.ontology import Ontology
from agrilogic.scene import GROUND_TRUTH_KEY, Scene, scene_from_json
from perception.boxes import clip_boxes

Table = Mapping[str, float]
Confusion = Mapping[str, Mapping[str, float]]


_V = TypeVar("_V")


def _ro(d: Mapping[str, _V]) -> Mapping[str, _V]:
    return MappingProxyType(dict(d))


@dataclass(frozen=True)
class ErrorModel:
    """Error rates (probabilities in [0, 1]); a token missing from a table means rate 0."""

    object_miss: Table = field(default_factory=lambda: _ro({}))
    label_confusion: Confusion = field(default_factory=lambda: _ro({}))
    colour_confusion: Confusion = field(default_factory=lambda: _ro({}))
    box_noise: float = 0.0
    false_objects: float = 0.0
    false_object_classes: Table = field(default_factory=lambda: _ro({"leaf": 1.0}))
    relation_miss: Table = field(default_factory=lambda: _ro({}))
    predicate_confusion: Confusion = field(default_factory=lambda: _ro({}))
    relation_fp: Table = field(default_factory=lambda: _ro({}))
    object_score_tp: float = 1.0
    object_score_fp: float = 0.5
    relation_score_tp: float = 1.0
    relation_score_fp: float = 0.5
    score_concentration: float = 20.0

    def __post_init__(self) -> None:
        for name in ("object_miss", "relation_miss", "relation_fp"):
            for tok, v in getattr(self, name).items():
                if not 0.0 <= v <= 1.0:
                    raise InputError(f"error model {name}[{tok}]", f"rate must be in [0, 1], got {v}")
        for name in ("label_confusion", "colour_confusion", "predicate_confusion"):
            for tok, row in getattr(self, name).items():
                if any(v < 0 for v in row.values()) or sum(row.values()) > 1.0 + 1e-9:
                    raise InputError(f"error model {name}[{tok}]", "off-diagonal rates must be >= 0 and sum to <= 1")
        if self.box_noise < 0 or self.false_objects < 0 or self.score_concentration <= 0:
            raise InputError("error model", "box_noise, false_objects >= 0 and score_concentration > 0")


def _beta(rng: np.random.Generator, mean: float, conc: float) -> float:
    if mean >= 1.0 or mean <= 0.0:
        return float(np.clip(mean, 0.0, 1.0))
    return float(rng.beta(mean * conc, (1 - mean) * conc))


def _confuse(rng: np.random.Generator, token: str, table: Confusion) -> str:
    row = table.get(token, {})
    u = rng.random()
    acc = 0.0
    for other in sorted(row):
        acc += row[other]
        if u < acc:
            return other
    return token


def perturb(scene: Scene, model: ErrorModel, seed: int, onto: Ontology | None = None) -> dict[str, object]:
    """One imperfect version of ``scene`` (a raw core scene; same seed, same output)."""
    onto = onto or Ontology.load()
    rng = np.random.default_rng(seed)
    colours = dict(onto.attribute_kinds)["colour"]
    conc = model.score_concentration
    width = float(scene.extras.get("width", 0) or 0) or max([o.bbox_px[2] for o in scene.objects] + [1.0])
    height = float(scene.extras.get("height", 0) or 0) or max([o.bbox_px[3] for o in scene.objects] + [1.0])
    out_objects: list[dict[str, Any]] = []
    for o in scene.objects:
        if rng.random() < model.object_miss.get(o.cls, 0.0):
            continue
        cls = _confuse(rng, o.cls, model.label_confusion)
        x1, y1, x2, y2 = o.bbox_px
        noise = rng.normal(0.0, model.box_noise, 4) * np.array([x2 - x1, y2 - y1, x2 - x1, y2 - y1])
        box = clip_boxes(np.array([[x1, y1, x2, y2]]) + noise, width, height)[0]
        colour = [a for a in o.attributes if a in colours]
        attrs: list[str] = []
        if cls in onto.ripeness_classes:
            c = _confuse(rng, colour[0], model.colour_confusion) if colour else str(rng.choice(colours))
            attrs = [c]
        score = _beta(rng, model.object_score_tp if cls == o.cls else model.object_score_fp, conc)
        out_objects.append({"id": o.id, "class": cls, "bbox": [round(float(v), 2) for v in box],
                            "score": round(score, 6), "attributes": attrs, "_true": cls == o.cls})
    next_id = max([o.id for o in scene.objects] + [0]) + 1
    classes = sorted(model.false_object_classes)
    weights = np.array([model.false_object_classes[c] for c in classes], dtype=float)
    for _ in range(int(rng.poisson(model.false_objects)) if scene.objects and classes else 0):
        src = scene.objects[int(rng.integers(len(scene.objects)))].bbox_px
        bw, bh = src[2] - src[0], src[3] - src[1]
        shift = rng.uniform(-1.0, 1.0, 2) * np.array([bw, bh])
        box = clip_boxes(np.array([[src[0] + shift[0], src[1] + shift[1], src[2] + shift[0], src[3] + shift[1]]]),
                         width, height)[0]
        cls = str(rng.choice(classes, p=weights / weights.sum()))
        attrs = [str(rng.choice(colours))] if cls in onto.ripeness_classes else []
        out_objects.append({"id": next_id, "class": cls, "bbox": [round(float(v), 2) for v in box],
                            "score": round(_beta(rng, model.object_score_fp, conc), 6), "attributes": attrs,
                            "_true": False})
        next_id += 1
    kept = {o["id"] for o in out_objects}
    relations: dict[tuple[int, str, int], float] = {}
    for r in scene.relations:
        if r.subject not in kept or r.object not in kept:
            continue
        if rng.random() < model.relation_miss.get(r.predicate, 0.0):
            continue
        pred = _confuse(rng, r.predicate, model.predicate_confusion)
        mean = model.relation_score_tp if pred == r.predicate else model.relation_score_fp
        relations[(r.subject, pred, r.object)] = _beta(rng, mean, conc)
    ids = sorted(kept)
    for pred in onto.relations:
        rate = model.relation_fp.get(pred, 0.0)
        if rate <= 0:
            continue
        draws = rng.random((len(ids), len(ids)))
        for a, s in enumerate(ids):
            for b, o in enumerate(ids):
                if s != o and draws[a, b] < rate and (s, pred, o) not in relations:
                    relations[(s, pred, o)] = _beta(rng, model.relation_score_fp, conc)
    for obj in out_objects:
        del obj["_true"]
    # a perturbed scene is no longer ground truth, whatever its source declared
    extras = {k: v for k, v in scene.extras.items() if k != GROUND_TRUTH_KEY}
    out: dict[str, object] = {"scene_id": scene.scene_id, **extras}
    out["objects"] = out_objects
    out["relations"] = [{"subject": s, "predicate": p, "object": o, "score": round(v, 6)}
                        for (s, p, o), v in sorted(relations.items())]
    out["perception_error_seed"] = seed
    return out


def perturb_scene(scene: Scene | Mapping[str, object], model: ErrorModel | str, seed: int,
                  onto: Ontology | None = None) -> Scene:
    """:func:`perturb`, with the model given by preset name or value, checked as a core scene."""
    if isinstance(model, str):
        model = preset(model)
    if not isinstance(scene, Scene):
        scene = scene_from_json(dict(scene), str(scene.get("scene_id", "<scene>")), onto)
    return scene_from_json(perturb(scene, model, seed, onto), scene.source, onto)


_ALL_PREDICATES = ("occluded", "attached_to", "near", "in_front_of")


def _uniform(rate: float, tokens: tuple[str, ...] = _ALL_PREDICATES) -> Mapping[str, float]:
    return _ro(dict.fromkeys(tokens, rate))


PERFECT = ErrorModel()

MILD = ErrorModel(
    object_miss=_ro({"fruit": 0.03, "leaf": 0.05, "stem": 0.05, "pedicel": 0.10}),
    label_confusion=_ro({"pedicel": _ro({"stem": 0.05}), "stem": _ro({"pedicel": 0.03})}),
    colour_confusion=_ro({"yellow": _ro({"red": 0.05, "green": 0.05}), "red": _ro({"yellow": 0.03})}),
    box_noise=0.03, false_objects=0.3,
    relation_miss=_ro({"occluded": 0.10, "attached_to": 0.15, "near": 0.10, "in_front_of": 0.20}),
    relation_fp=_uniform(0.005),
    object_score_tp=0.9, object_score_fp=0.4, relation_score_tp=0.8, relation_score_fp=0.3,
)

# Shaped after the paper's SGDet row (Table 6: OD 67.8, OCA 75.2, Rel R@50 35.0 / mR@50 22.1,
# Attr R@50 64.0 / mR@50 47.0): thin organs (stem, pedicel) are missed and confused most, the
# rare predicates (attached_to, in_front_of in Table 1) are missed more than occluded / near,
# and scores are only loosely separated. Measured values of this preset on drawn canopies are
# in docs/perception.md; they land near, not on, the paper's figures.
PAPER_SGDET = ErrorModel(
    object_miss=_ro({"fruit": 0.10, "leaf": 0.15, "stem": 0.25, "pedicel": 0.30}),
    label_confusion=_ro({"fruit": _ro({"leaf": 0.10}), "leaf": _ro({"fruit": 0.12, "stem": 0.12}),
                         "stem": _ro({"pedicel": 0.25, "leaf": 0.05}), "pedicel": _ro({"stem": 0.35})}),
    colour_confusion=_ro({"red": _ro({"yellow": 0.30}), "yellow": _ro({"red": 0.30, "green": 0.20}),
                          "green": _ro({"yellow": 0.30})}),
    box_noise=0.08, false_objects=1.5,
    false_object_classes=_ro({"leaf": 0.5, "fruit": 0.2, "stem": 0.15, "pedicel": 0.15}),
    relation_miss=_ro({"occluded": 0.15, "attached_to": 0.6, "near": 0.15, "in_front_of": 0.7}),
    predicate_confusion=_ro({"occluded": _ro({"in_front_of": 0.05, "near": 0.05}),
                             "in_front_of": _ro({"occluded": 0.1}), "attached_to": _ro({"near": 0.1})}),
    relation_fp=_ro({"occluded": 0.02, "attached_to": 0.005, "near": 0.03, "in_front_of": 0.01}),
    object_score_tp=0.7, object_score_fp=0.45, relation_score_tp=0.55, relation_score_fp=0.35,
    score_concentration=8.0,
)

# PredCls- and SGCls-shaped variants: the same relation errors on GT boxes (and, for SGCls,
# GT boxes with the SGDet label confusion).
PAPER_PREDCLS = replace(PAPER_SGDET, object_miss=_ro({}), label_confusion=_ro({}), colour_confusion=_ro({}),
                        box_noise=0.0, false_objects=0.0, object_score_tp=1.0, object_score_fp=1.0,
                        relation_miss=_ro({"occluded": 0.25, "attached_to": 0.75, "near": 0.25,
                                           "in_front_of": 0.8}))
PAPER_SGCLS = replace(PAPER_PREDCLS, label_confusion=PAPER_SGDET.label_confusion,
                      colour_confusion=PAPER_SGDET.colour_confusion, object_score_tp=0.8, object_score_fp=0.5)

PRESETS: Mapping[str, ErrorModel] = _ro({
    "perfect": PERFECT, "mild": MILD, "paper_predcls": PAPER_PREDCLS, "paper_sgcls": PAPER_SGCLS,
    "paper_sgdet": PAPER_SGDET,
})


def preset(name: str) -> ErrorModel:
    """A named preset (``perfect``, ``mild``, ``paper_predcls``, ``paper_sgcls``, ``paper_sgdet``)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise InputError("error model", f"unknown preset {name!r} (expected one of: {', '.join(PRESETS)})") from None


def scale_relations(model: ErrorModel, quality: float) -> ErrorModel:
    """Sweep relation quality: 1 keeps ``model``'s relation errors, 0 removes them, 2 doubles them."""
    if quality < 0:
        raise InputError("error model", f"quality scale must be >= 0, got {quality}")
    return replace(
        model,
        relation_miss=_ro({k: min(1.0, v * quality) for k, v in model.relation_miss.items()}),
        relation_fp=_ro({k: min(1.0, v * quality) for k, v in model.relation_fp.items()}),
    )
