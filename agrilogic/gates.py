"""Admission gates (Section 3.2.5): which predictions become FACTs.

Nodes: admitted if s_i^obj >= tau_det. Edges: at most one predicate per ordered
pair, the highest-scoring (Eq. 20), then the top K_rel triplets ranked by
s_ij = s_i * s_j * s_rel (Eq. 15). Ties at the K_rel cut go to the predicate earlier in
the ontology's order (occluded, attached_to, near, in_front_of), then to the lower
(subject, object). A scene that declares itself ground truth (``"ground_truth": true``,
as a simulator bundle's scene.json does) keeps every relation unless K_rel is given
(:meth:`AdmissionConfig.for_scene`). The gate never edits g(.) itself; it only decides what
g(.) sees, and reports what it dropped.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TypedDict

from agrilogic.errors import InputError
from agrilogic.scene import Relation, Scene

#: K_rel of the paper's Table 1 operating point.
PAPER_K_REL = 100


@dataclass(frozen=True)
class AdmissionConfig:
    """Gate thresholds. Defaults follow the paper's Table 1 operating point."""

    tau_det: float = 0.05
    k_rel: int = PAPER_K_REL

    def __post_init__(self) -> None:
        if not 0.0 <= self.tau_det <= 1.0:
            raise InputError("gates", f"tau_det must be in [0, 1], got {self.tau_det}")
        if self.k_rel < 0:
            raise InputError("gates", f"k_rel must be >= 0, got {self.k_rel}")

    @classmethod
    def for_scene(cls, scene: Scene, tau_det: float = 0.05, k_rel: int | None = None) -> AdmissionConfig:
        """The gates for ``scene``: ``k_rel`` when given; else every relation of a scene that
        declares itself ground truth (its relations all score 1.0, so a cut would fall among
        equal scores), and the paper's K_rel = 100 (Table 1) for any other scene."""
        if k_rel is None:
            k_rel = max(PAPER_K_REL, len(scene.relations)) if scene.ground_truth else PAPER_K_REL
        return cls(tau_det=tau_det, k_rel=k_rel)


class DroppedJson(TypedDict):
    kind: str
    item: list[int | str]
    reason: str


class GatesJson(TypedDict, total=False):
    """The admission gates: tau_det [score], K_rel [relations] (a trial record's ``config.gates``)."""

    tau_det: float
    k_rel: int


class GateReportJson(GatesJson, total=False):
    """A trial record's ``facts.gates``: the gates and what they dropped (:meth:`GateReport.to_json`)."""

    dropped: list[DroppedJson]


@dataclass(frozen=True)
class Dropped:
    """One thing a gate refused, and why (``below_tau_det``, ``dangling``, ``pair_duplicate``, ``over_k_rel``)."""

    kind: str
    item: tuple[int] | tuple[int, str, int]  # an object's id, or a relation's triplet
    reason: str

    def to_json(self) -> DroppedJson:
        return {"kind": self.kind, "item": list(self.item), "reason": self.reason}


@dataclass(frozen=True)
class GateReport:
    """The admitted scene and everything that was dropped, in a stable order."""

    scene: Scene
    dropped: tuple[Dropped, ...]
    config: AdmissionConfig

    def to_json(self) -> GateReportJson:
        return {
            "tau_det": self.config.tau_det,
            "k_rel": self.config.k_rel,
            "dropped": [d.to_json() for d in self.dropped],
        }


def _triplet(rel: Relation) -> tuple[int, str, int]:
    return (rel.subject, rel.predicate, rel.object)


def admit(scene: Scene, config: AdmissionConfig | None = None, predicate_order: tuple[str, ...] = ()) -> GateReport:
    """Apply the node and edge gates.

    Ties are broken deterministically: for one pair, the predicate earlier in
    ``predicate_order`` (the ontology order) wins; in the K_rel ranking, among equal
    s_ij the predicate earlier in ``predicate_order`` wins (so ``occluded``, which the
    rules read, goes before ``in_front_of``, which none does), then the lower
    (subject, object).
    """
    config = config or AdmissionConfig()
    dropped: list[Dropped] = []
    kept_objects = []
    for obj in scene.objects:
        if obj.score < config.tau_det:
            dropped.append(Dropped("object", (obj.id,), "below_tau_det"))
        else:
            kept_objects.append(obj)
    scores = {o.id: o.score for o in kept_objects}

    order = {p: k for k, p in enumerate(predicate_order)}
    best: dict[tuple[int, int], Relation] = {}
    for rel in scene.relations:
        if rel.subject not in scores or rel.object not in scores:
            dropped.append(Dropped("relation", _triplet(rel), "dangling"))
            continue
        pair = (rel.subject, rel.object)
        held = best.get(pair)
        if held is None:
            best[pair] = rel
            continue
        new_key = (-rel.score, order.get(rel.predicate, len(order)), rel.predicate)
        old_key = (-held.score, order.get(held.predicate, len(order)), held.predicate)
        loser = held if new_key < old_key else rel
        best[pair] = rel if new_key < old_key else held
        dropped.append(Dropped("relation", _triplet(loser), "pair_duplicate"))

    def rank(rel: Relation) -> tuple[float, int, str, int, int]:
        s_ij = scores[rel.subject] * scores[rel.object] * rel.score  # Eq. (15)
        return (-s_ij, order.get(rel.predicate, len(order)), rel.predicate, rel.subject, rel.object)

    ranked = sorted(best.values(), key=rank)
    kept = ranked[: config.k_rel]
    dropped.extend(Dropped("relation", _triplet(r), "over_k_rel") for r in ranked[config.k_rel :])
    kept_sorted = tuple(sorted(kept, key=_triplet))
    admitted = replace(scene, objects=tuple(kept_objects), relations=kept_sorted)
    dropped.sort(key=lambda d: (d.kind, d.reason, tuple(str(x) for x in d.item)))
    return GateReport(admitted, tuple(dropped), config)
