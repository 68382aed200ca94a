"""Per-predicate relation recall of what the planner saw, from a campaign's own records.

With imperfect perception (``noise:PRESET``, ``sgg:CHECKPOINT``) every record holds the
ground-truth scene graph, the perceived one, and both FACT sets. This module scores the
*admitted* relations (the perceived graph cut to the relations and objects the admission
gates let through, i.e. what the planner read) against the *ground-truth FACT set* (the
ground-truth graph through the same gates with K_rel keeping all, so one predicate per
ordered pair, as the planner would have read it) with the project's SGG evaluator,
:class:`perception.recall.RecallAccumulator`: graph-constrained triplet recall, a triplet
matching when both classes and the predicate agree and both boxes overlap with IoU >= 0.5.

Reported per predicate at K = 50 (the standard R@50 of Table 6) and at K = K_rel (every
admitted relation: the recall of the whole FACT set the planner saw). Paired records share
one observation, so each trial (pair id) is scored once. With ``--perception gt`` the
planner reads the ground truth itself and the recall is 1.0 by construction; nothing is
scored.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from agrilogic.eval.records.trial_json import SceneGraphJson, TrialJson
from agrilogic.scene import scene_from_json
from perception.graph import default_vocab, ground_truth, prediction_from_scene
from perception.recall import RecallAccumulator

#: The standard K of Table 6.
STANDARD_K = 50
_OBJ = re.compile(r"^obj\((-?\d+),")
_REL = re.compile(r"^rel\((-?\d+),([a-z_]+),(-?\d+)\)$")


@dataclass(frozen=True)
class PredicateRecall:
    """One predicate's recall at each K (None: no ground-truth triplet of it in any scored scene).

    ``gt_triplets``: its triplets in the ground-truth FACT sets, summed over the scenes;
    ``scenes``: how many scenes hold at least one.
    """

    predicate: str
    gt_triplets: int
    scenes: int
    recall: Mapping[int, float | None]


@dataclass(frozen=True)
class SggRecall:
    """The relation recall of a run's admitted FACTs, or why it was not scored.

    Attributes:
        perception: the run's perception spec(s), e.g. ``noise:paper_sgdet``.
        status: ``scored``; ``by_construction`` (``--perception gt``: 1.0, nothing scored);
            ``not_logged`` (the records hold no scene graphs).
        ks: the K of R@K (50 and the gate's K_rel).
        scenes: scenes with ground-truth relations that were scored (one per trial).
        recall, mean_recall: K -> R@K and mR@K in [0, 1] (empty unless scored).
        predicates: per-predicate recall, in ontology order.
        note: one sentence on what was scored against what.
    """

    perception: str
    status: str
    ks: tuple[int, ...]
    scenes: int
    recall: Mapping[int, float]
    mean_recall: Mapping[int, float]
    predicates: tuple[PredicateRecall, ...]
    note: str

    @property
    def scored(self) -> bool:
        return self.status == "scored"

    def to_json(self) -> dict[str, object]:
        return {"perception": self.perception, "status": self.status, "ks": list(self.ks), "scenes": self.scenes,
                "recall": {str(k): v for k, v in self.recall.items()},
                "mean_recall": {str(k): v for k, v in self.mean_recall.items()},
                "per_predicate": [{"predicate": p.predicate, "gt_triplets": p.gt_triplets, "scenes": p.scenes,
                                   "recall": {str(k): v for k, v in p.recall.items()}} for p in self.predicates],
                "note": self.note}


def restrict(graph: SceneGraphJson, atoms: Sequence[str], where: str = "<scene>") -> SceneGraphJson:
    """``graph`` cut to the objects and relations that are FACTs in ``atoms`` (what the gates admitted).

    Raises:
        SceneError: ``graph`` breaks the scene contract (a hand-edited log: a relation without its
            ``object``, a string for the objects); checked before any field is read.
    """
    scene_from_json(graph, where)
    objects = {int(m.group(1)) for a in atoms if (m := _OBJ.match(a))}
    rels = {(int(m.group(1)), m.group(2), int(m.group(3))) for a in atoms if (m := _REL.match(a))}
    kept_objects = [o for o in graph.get("objects", []) if int(o["id"]) in objects]
    kept_relations = [r for r in graph.get("relations", [])
                      if (int(r["subject"]), str(r["predicate"]), int(r["object"])) in rels]
    return {**graph, "objects": kept_objects, "relations": kept_relations}


def _pair(raw: TrialJson) -> str:
    cfg = raw.get("config") or {}
    return str(cfg.get("pair") or raw.get("trial_id"))


def _k_rel(records: Sequence[TrialJson]) -> int:
    for raw in records:
        gates = (raw.get("facts") or {}).get("gates") or (raw.get("config") or {}).get("gates") or {}
        if "k_rel" in gates:
            return int(gates["k_rel"])
    return 100


def _result(perception: str, status: str, note: str, ks: tuple[int, ...] = ()) -> SggRecall:
    return SggRecall(perception, status, ks, 0, {}, {}, (), note)


def score_records(records: Sequence[TrialJson]) -> SggRecall:
    """Score the admitted relations of every trial against its ground-truth FACT set.

    Raises:
        InputError: a logged scene graph that breaks the scene contract.
    """
    specs = sorted({str((r.get("config") or {}).get("perception", "gt")) for r in records})
    perception = ", ".join(specs) or "gt"
    seen: set[str] = set()
    scenes: list[tuple[TrialJson, SceneGraphJson, SceneGraphJson]] = []  # (record, ground truth, perceived)
    for raw in records:
        if _pair(raw) in seen:
            continue
        seen.add(_pair(raw))
        scene = raw.get("scene") or {}
        predicted, truth = scene.get("predicted"), scene.get("ground_truth")
        if predicted is not None and truth is not None:
            scenes.append((raw, truth, predicted))
    if not scenes:
        if specs == ["gt"]:
            return _result(perception, "by_construction",
                           "--perception gt: the planner reads the ground-truth scene graph, so the admitted "
                           "relations are the ground-truth FACTs and their recall is 1.0 by construction "
                           "(nothing to score).")
        return _result(perception, "not_logged",
                       "not scored: the records hold no perceived scene graph beside the ground truth.")
    k_rel = _k_rel([raw for raw, _, _ in scenes])
    ks = tuple(sorted({STANDARD_K, k_rel})) if k_rel > STANDARD_K else (STANDARD_K,)
    vocab = default_vocab()
    acc = RecallAccumulator(vocab.predicates, ks, graph_constraint=True)
    triplets: Counter[str] = Counter()
    present: Counter[str] = Counter()
    scored = 0
    for raw, truth, predicted in scenes:
        facts = raw["facts"]
        where = f"{raw.get('trial_id')}: scene"
        gt = ground_truth(restrict(truth, facts["ground_truth"], f"{where}.ground_truth"), vocab)
        pred = prediction_from_scene(restrict(predicted, facts["admitted"], f"{where}.predicted"), vocab)
        if acc.add(gt, pred) is None:
            continue  # no ground-truth relation: skipped, as in the SGG protocol
        scored += 1
        names = [vocab.predicates[int(p)] for p in gt.relations[:, 2]]
        triplets.update(names)
        present.update(set(names))
    result = acc.result()
    per = tuple(PredicateRecall(p, triplets[p], present[p], {k: result.per_predicate[k][p] for k in ks})
                for p in vocab.predicates)
    note = (f"Admitted relations (what the planner read) against the ground-truth FACT set, per predicate, with "
            f"perception.recall (graph constraint, IoU >= 0.5; per-scene recall averaged over the scenes holding "
            f"the predicate), over {scored} scene(s); R@{STANDARD_K} is the standard protocol (Table 6)"
            + (f", R@{ks[-1]} counts every admitted relation (K_rel = {k_rel})." if len(ks) > 1 else
               f" and counts every admitted relation (K_rel = {k_rel})."))
    return SggRecall(perception, "scored", ks, scored, dict(result.recall), dict(result.mean_recall), per, note)
