"""The counterfactual replay: each cooperation flip re-planned with its suspected FACT edited.

* **Counterfactual replay** takes each cooperation flip (missed or unnecessary cooperation)
  and edits the one suspected FACT on the decision's target: for a missed cooperation it adds
  the missing ``rel(target,occluded,leaf)`` of the ground truth (with the leaf's and the
  target's object FACTs when perception missed them), for an unnecessary one it removes the
  admitted ``occluded`` FACTs on the target whose flexible occluder the ground truth does not
  have. Then it re-plans and reports how many flips the edit resolves, beside the deductive
  cause (Table 9) and the cause read off the FACT sets.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TypedDict

from agrilogic.errors import InputError
from agrilogic.eval.metrics.attribution import deductive_cause, flip_kind, observed_cause
from agrilogic.eval.records.log import flexible_occluders, record_from_json
from agrilogic.eval.records.trial_json import SceneGraphJson, TrialJson
from agrilogic.eval.replay.replanner import Decision, DecisionJson, Replanner, admitted_scene, decision_of
from agrilogic.eval.trial.spec import GT_K_REL
from agrilogic.facts import FactSet, RelationFact
from agrilogic.scene import scene_from_json
from agrilogic.solver.ruleset import RuleSet


def _atom_sets(atoms: Sequence[str]) -> tuple[dict[int, str], set[int]]:
    """(class by object id, flexible ids) of a FACT atom list."""
    classes: dict[int, str] = {}
    flexible: set[int] = set()
    for a in atoms:
        if a.startswith("obj("):
            i, cls = a[4:-1].split(",")
            classes[int(i)] = cls
        elif a.startswith("attr(") and a.endswith(",flexible)"):
            flexible.add(int(a[5:-len(",flexible)")]))
    return classes, flexible


Edit = tuple[str, int, int]  # ("add_obj" | "relabel" | "add_rel" | "remove_rel", subject/object id, object id)


def suspected_edits(record: TrialJson, rules: RuleSet | None = None) -> tuple[list[Edit], str, int | None]:
    """The FACT edits a cooperation flip points at: (edits, kind, target).

    Missed cooperation: every ground-truth ``rel(target,occluded,j)`` with a flexible ``j`` that
    was not admitted is added (with ``obj(j, ...)`` and the target's object FACT when they are
    missing or mislabelled). Unnecessary cooperation: every admitted ``rel(target,occluded,j)``
    with a flexible ``j`` that the ground truth lacks is removed. No edit: the flip does not rest
    on an ``occluded`` FACT of the target (the planner's reasoning, not perception). "A flexible
    occluder" is asp/domain.lp's ``flexible_occluder/2``, solved on each FACT set with ``rules``.
    """
    ref, plan = record["reference"], record.get("plan")
    planned_coop = bool(plan and plan["cooperation"])
    kind = "missed" if ref["cooperation"] and not planned_coop else "unnecessary"
    target = plan["target_id"] if planned_coop and plan else ref["target_id"]
    if target is None:
        return [], kind, None
    gt_cls, _ = _atom_sets(record["facts"]["ground_truth"])
    ad_cls, ad_flex = _atom_sets(record["facts"]["admitted"])
    gt_pairs = flexible_occluders(record["facts"]["ground_truth"], rules)
    ad_pairs = flexible_occluders(record["facts"]["admitted"], rules)
    edits: list[Edit] = []
    if kind == "missed":
        for i, j in sorted(gt_pairs):
            if i != target or (i, j) in ad_pairs:
                continue
            for oid in (i, j):
                if oid not in ad_cls:
                    edits.append(("add_obj", oid, oid))
                elif ad_cls[oid] != gt_cls.get(oid) or (oid == j and j not in ad_flex):
                    edits.append(("relabel", oid, oid))
            edits.append(("add_rel", i, j))
    else:
        for i, j in sorted(ad_pairs):
            if i == target and (i, j) not in gt_pairs:
                edits.append(("remove_rel", i, j))
    return list(dict.fromkeys(edits)), kind, target


def edit_text(e: Edit, record: TrialJson) -> str:
    what, i, j = e
    gt_cls = _atom_sets(record["facts"]["ground_truth"])[0]
    if what == "add_obj":
        return f"add obj({i},{gt_cls.get(i, '?')})"
    if what == "relabel":
        return f"relabel obj({i},{gt_cls.get(i, '?')})"
    return f"{'add' if what == 'add_rel' else 'remove'} rel({i},occluded,{j})"


def edit_scene(record: TrialJson) -> tuple[SceneGraphJson | None, list[str], str]:
    """The admitted scene graph with the suspected edits applied: (scene, edits as text, kind).

    The scene carries the edits for the motion layer (an added leaf gets its ground-truth box
    and depth); the FACT set the planner sees is edited directly (:func:`edited_facts`), so the
    admission gates cannot undo the edit. ``scene`` is None when there is nothing to edit.
    """
    edits, kind, _ = suspected_edits(record)
    if not edits:
        return None, [], kind
    gt = record["scene"]["ground_truth"]
    scene: SceneGraphJson = json.loads(json.dumps(admitted_scene(record)))  # a deep copy
    objects = {int(o["id"]): o for o in scene["objects"]}
    gt_objects = {int(o["id"]): o for o in gt["objects"]}
    for what, i, j in edits:
        if what == "add_obj" and i in gt_objects:
            obj = json.loads(json.dumps(gt_objects[i]))
            scene["objects"].append(obj)
            objects[i] = obj
        elif what == "relabel" and i in objects and i in gt_objects:
            objects[i]["class"] = gt_objects[i]["class"]
            objects[i]["attributes"] = list(gt_objects[i].get("attributes", []))
        elif what == "add_rel":
            scene["relations"] = [r for r in scene["relations"] if (r["subject"], r["object"]) != (i, j)]
            scene["relations"].append({"subject": i, "predicate": "occluded", "object": j, "score": 1.0})
        elif what == "remove_rel":
            scene["relations"] = [r for r in scene["relations"]
                                  if (r["subject"], r["predicate"], r["object"]) != (i, "occluded", j)]
    return scene, [edit_text(e, record) for e in edits], kind


def edited_facts(rp: Replanner, record: TrialJson, scene: SceneGraphJson) -> FactSet:
    """The logged admitted FACT set with the suspected edits applied, FACT by FACT."""
    edits, _, _ = suspected_edits(record)
    base = rp.facts(admitted_scene(record))
    truth = rp.facts(record["scene"]["ground_truth"], GT_K_REL)
    objects = {o.id: o for o in base.objects}
    gt_objects = {o.id: o for o in truth.objects}
    relations = {(r.subject, r.object): r for r in base.relations}  # one predicate per pair (Eq. 20)
    for what, i, j in edits:
        if what in ("add_obj", "relabel") and i in gt_objects:
            objects[i] = gt_objects[i]
        elif what == "add_rel":
            relations[(i, j)] = RelationFact(i, "occluded", j, 1000)
        elif what == "remove_rel" and (i, j) in relations and relations[(i, j)].predicate == "occluded":
            del relations[(i, j)]
    gates = dataclasses.replace(base.gates, scene=scene_from_json(dict(scene), str(scene.get("scene_id", "edited"))))
    return FactSet(base.scene_id, tuple(sorted(objects.values(), key=lambda o: o.id)),
                   tuple(sorted(relations.values(), key=lambda r: (r.subject, r.predicate, r.object))), gates)


class FlipJson(TypedDict):
    """One :class:`FlipRow` in ``replay.json``."""

    trial_id: str
    planner: str
    kind: str
    deductive_cause: str
    observed_cause: str | None
    edits: list[str]
    replanned: DecisionJson | None
    resolved: bool


@dataclass(frozen=True)
class FlipRow:
    trial_id: str
    planner: str
    kind: str
    deductive: str
    observed: str | None
    edits: tuple[str, ...]
    replanned: Decision | None

    @property
    def resolved(self) -> bool:
        return self.replanned is not None and self.replanned[1] == (self.kind == "missed")

    def to_json(self) -> FlipJson:
        return {"trial_id": self.trial_id, "planner": self.planner, "kind": self.kind,
                "deductive_cause": self.deductive, "observed_cause": self.observed, "edits": list(self.edits),
                "replanned": None if self.replanned is None else list(self.replanned),
                "resolved": self.resolved}


def counterfactual_replay(records: Sequence[TrialJson]) -> list[FlipRow]:
    """Edit the suspected FACT of every cooperation flip and re-plan."""
    rows = []
    for record in records:
        trial = record_from_json(record, str(record["trial_id"]))
        kind = flip_kind(trial)
        if kind is None:
            continue
        scene, edits, _ = edit_scene(record)
        replanned = None
        rp = Replanner(record)
        if scene is not None:
            try:
                facts = edited_facts(rp, record, scene)
            except InputError:
                facts = None
            if facts is not None:
                replanned = decision_of(rp.plan(facts, scene))
        rows.append(FlipRow(str(record["trial_id"]), str(record["config"].get("label", rp.spec.name)), kind,
                            deductive_cause(trial, kind), observed_cause(trial, kind), tuple(edits), replanned))
    return rows
