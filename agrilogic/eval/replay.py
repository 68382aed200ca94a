"""Interventional replay of a campaign: what the decision would have been with other FACTs.

Both replays re-plan from the scene graphs logged in each record (no simulation, no
execution), with the record's planner, decoding, rules, gates and seed, so a re-plan on the
logged admitted FACTs gives back the logged decision (checked, and reported as
``reproduced``).

* **Oracle replay** re-plans every trial on the *ground-truth* FACTs (the ground-truth graph
  through the same g(.), with K_rel large enough to keep every relation). The decision
  agreement it reaches is the headroom the planner has once perception is perfect; the paper
  could only bound it (its 0.96 for cooperation, the deductive "if every perception flip were
  corrected").
* **Counterfactual replay** takes each cooperation flip (missed or unnecessary cooperation)
  and edits the one suspected FACT on the decision's target: for a missed cooperation it adds
  the missing ``rel(target,occluded,leaf)`` of the ground truth (with the leaf's and the
  target's object FACTs when perception missed them), for an unnecessary one it removes the
  admitted ``occluded`` FACTs on the target whose flexible occluder the ground truth does not
  have. Then it re-plans and reports how many flips the edit resolves, beside the deductive
  cause (Table 9) and the cause read off the FACT sets.

The motion gate is used as in the campaign (``--arms robot``: the gate of the logged robot
model, seeded with the trial's seed, screening the scene the FACTs came from), because the
solver and language-model planners re-plan around infeasible steps; with ``--arms proxy``
the proxy's reach check stands in, as it did in the campaign.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agrilogic.errors import InputError
from agrilogic.eval.campaign_log import flexible_occluders, record_from_json, truth_ids, truth_target
from agrilogic.eval.screening import Screening
from agrilogic.eval.trial_plan import plan_asp, plan_llm, plan_rules
from agrilogic.eval.trial_resources import Modules, _arms, _rules
from agrilogic.eval.trial_spec import GT_K_REL, PlannerSpec, TrialConfig
from agrilogic.ruleset import RuleSet

REPLAY_VERSION = 1


def _decision(plan: Mapping[str, Any] | None) -> tuple[str | None, bool, int | None]:
    if plan is None:
        return None, False, None
    return str(plan["task"]), bool(plan["cooperation"]), plan["target_id"]


def _agrees(decision: tuple[str | None, bool, int | None], ref: Mapping[str, Any],
            truth: Mapping[str, str] | None = None) -> dict[str, bool]:
    """Agreement with the reference; ``truth`` maps a perceived target id to its ground-truth id."""
    task, coop, raw_target = decision
    target, ref_target = truth_target(raw_target, truth), truth_target(ref["target_id"])
    return {"task": task == ref["task"], "cooperation": coop == bool(ref["cooperation"]),
            "target": task is not None and target == ref_target,
            "decision": task == ref["task"] and coop == bool(ref["cooperation"]) and task is not None
            and target == ref_target}


def _trial_config(record: Mapping[str, Any]) -> TrialConfig:
    cfg = record["config"]
    gates = cfg.get("gates") or {}
    return TrialConfig(perception=str(cfg.get("perception", "gt")), mix=cfg.get("mix"),
                       width=int(cfg.get("width", 320)), height=int(cfg.get("height", 180)),
                       arms=str(cfg.get("arms", "proxy")), robot=cfg.get("robot_path"),
                       tau_det=float(gates.get("tau_det", 0.05)), k_rel=int(gates.get("k_rel", 100)),
                       constants=tuple(f"{k}={v}" for k, v in (cfg.get("constants") or {}).items()),
                       rules=tuple(cfg.get("rules") or ()), confidence=str(cfg.get("confidence", "off")),
                       # logs written before the clearing push used Eq. (27)
                       push_direction=str(cfg.get("push_direction", "paper")))


def _planner_spec(record: Mapping[str, Any]) -> PlannerSpec:
    cfg = record["config"]
    return PlannerSpec(str(cfg["planner"]), cfg.get("decoding"), dict(cfg.get("llm") or {}))


class Replanner:
    """Re-plans a record's trial on a given scene graph with the record's planner and seed."""

    def __init__(self, record: Mapping[str, Any]) -> None:
        self.record = record
        self.cfg = _trial_config(record)
        self.spec = _planner_spec(record)
        self.seed = int(record["seed"])
        self.rules, self.verifier = _rules(self.cfg)
        arms = _arms(self.cfg.robot) if self.cfg.arms == "robot" else None
        self.gate = dataclasses.replace(arms.gate, seed=self.seed) if arms is not None else None

    def facts(self, scene: Mapping[str, Any], k_rel: int | None = None) -> Any:
        from agrilogic.facts import build_facts
        from agrilogic.gates import GateConfig
        from agrilogic.scene import scene_from_json

        gates = GateConfig(self.cfg.tau_det, k_rel if k_rel is not None else self.cfg.effective_k_rel)
        return build_facts(scene_from_json(dict(scene), str(scene.get("scene_id", "scene"))), gates)

    def plan(self, facts: Any, scene: Mapping[str, Any]) -> dict[str, Any] | None:
        """The accepted plan (feasible by the campaign's screening), or None (also when the
        campaign's ``--confidence`` check withholds it: re-observe)."""
        from agrilogic.eval.trial_confidence import assess, planner_group

        screening = Screening(self.gate, scene)
        modules = Modules()
        mode = self.cfg.confidence
        if self.spec.name == "rules":
            d = plan_rules(facts, self.rules, self.verifier, screening, modules)
        elif self.spec.name == "asp":
            d = plan_asp(facts, self.rules, self.verifier, screening, scene, modules, planner_group(mode, "asp"))
        else:
            d = plan_llm(facts, self.verifier, self.spec, self.seed, screening, scene, modules)
        if d.plan is not None and mode != "off":
            feasible = not any(v.is_error for v in screening.violations(d.plan))
            conf = assess(mode, self.spec.name, self.rules, facts, d.plan, feasible)
            if conf is not None and conf.withheld:
                return None
        return d.plan


def _scene_admitted(record: Mapping[str, Any]) -> Mapping[str, Any]:
    scene = record.get("scene") or {}
    out: Mapping[str, Any] = scene.get("predicted") or scene["ground_truth"]
    return out


@dataclass(frozen=True)
class OracleRow:
    trial_id: str
    planner: str
    logged: tuple[str | None, bool, int | None]
    replayed_admitted: tuple[str | None, bool, int | None]
    oracle: tuple[str | None, bool, int | None]
    logged_agrees: dict[str, bool]
    oracle_agrees: dict[str, bool]

    @property
    def reproduced(self) -> bool:
        return self.logged == self.replayed_admitted

    def to_json(self) -> dict[str, Any]:
        return {"trial_id": self.trial_id, "planner": self.planner, "logged": list(self.logged),
                "replayed_on_admitted": list(self.replayed_admitted), "reproduced": self.reproduced,
                "oracle": list(self.oracle), "logged_agrees": self.logged_agrees,
                "oracle_agrees": self.oracle_agrees}


def _logged_plan(record: Mapping[str, Any]) -> Mapping[str, Any] | None:
    """The logged decision as the planner made it: an infeasible-aborted plan still counts."""
    return record.get("plan")


def oracle_replay(records: Sequence[Mapping[str, Any]], check_reproduced: bool = True) -> list[OracleRow]:
    """Re-plan every record on the ground-truth FACTs (and, to check, on its admitted FACTs)."""
    rows = []
    for record in records:
        rp = Replanner(record)
        ref = record["reference"]
        gt_scene = record["scene"]["ground_truth"]
        oracle = _decision(rp.plan(rp.facts(gt_scene, GT_K_REL), gt_scene))
        logged = _decision(_logged_plan(record))
        if check_reproduced:
            admitted_scene = _scene_admitted(record)
            again = _decision(rp.plan(rp.facts(admitted_scene), admitted_scene))
        else:
            again = logged
        rows.append(OracleRow(str(record["trial_id"]), rp.spec.name if rp.spec.name != "llm" else
                              f"llm-{rp.spec.decoding or 'free'}", logged, again, oracle,
                              _agrees(logged, ref, truth_ids(record)), _agrees(oracle, ref)))
    return rows


# ---------------------------------------------------------------------------------------------
# Counterfactual replay of the cooperation flips
# ---------------------------------------------------------------------------------------------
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


def suspected_edits(record: Mapping[str, Any], rules: RuleSet | None = None) -> tuple[list[Edit], str, int | None]:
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


def edit_text(e: Edit, record: Mapping[str, Any]) -> str:
    what, i, j = e
    gt_cls = _atom_sets(record["facts"]["ground_truth"])[0]
    if what == "add_obj":
        return f"add obj({i},{gt_cls.get(i, '?')})"
    if what == "relabel":
        return f"relabel obj({i},{gt_cls.get(i, '?')})"
    return f"{'add' if what == 'add_rel' else 'remove'} rel({i},occluded,{j})"


def edit_scene(record: Mapping[str, Any]) -> tuple[dict[str, Any] | None, list[str], str]:
    """The admitted scene graph with the suspected edits applied: (scene, edits as text, kind).

    The scene carries the edits for the motion layer (an added leaf gets its ground-truth box
    and depth); the FACT set the planner sees is edited directly (:func:`edited_facts`), so the
    admission gates cannot undo the edit. ``scene`` is None when there is nothing to edit.
    """
    edits, kind, _ = suspected_edits(record)
    if not edits:
        return None, [], kind
    gt = record["scene"]["ground_truth"]
    scene = json.loads(json.dumps(_scene_admitted(record)))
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


def edited_facts(rp: Replanner, record: Mapping[str, Any], scene: Mapping[str, Any]) -> Any:
    """The logged admitted FACT set with the suspected edits applied, FACT by FACT."""
    from agrilogic.facts import FactSet, RelationFact
    from agrilogic.scene import scene_from_json

    edits, _, _ = suspected_edits(record)
    base = rp.facts(_scene_admitted(record))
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


@dataclass(frozen=True)
class FlipRow:
    trial_id: str
    planner: str
    kind: str
    deductive: str
    observed: str | None
    edits: tuple[str, ...]
    replanned: tuple[str | None, bool, int | None] | None

    @property
    def resolved(self) -> bool:
        return self.replanned is not None and self.replanned[1] == (self.kind == "missed")

    def to_json(self) -> dict[str, Any]:
        return {"trial_id": self.trial_id, "planner": self.planner, "kind": self.kind,
                "deductive_cause": self.deductive, "observed_cause": self.observed, "edits": list(self.edits),
                "replanned": None if self.replanned is None else list(self.replanned),
                "resolved": self.resolved}


def counterfactual_replay(records: Sequence[Mapping[str, Any]]) -> list[FlipRow]:
    """Edit the suspected FACT of every cooperation flip and re-plan."""
    from agrilogic.eval.attribution import deductive_cause, flip_kind, observed_cause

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
                replanned = _decision(rp.plan(facts, scene))
        rows.append(FlipRow(str(record["trial_id"]), str(record["config"].get("label", rp.spec.name)), kind,
                            deductive_cause(trial, kind), observed_cause(trial, kind), tuple(edits), replanned))
    return rows


# ---------------------------------------------------------------------------------------------
# The report
# ---------------------------------------------------------------------------------------------
def _rate(num: int, den: int) -> str:
    return f"{num / den:.2f} ({num}/{den})" if den else "n/a (0/0)"


def summarise(oracle: Sequence[OracleRow], flips: Sequence[FlipRow]) -> dict[str, Any]:
    out: dict[str, Any] = {"replay_version": REPLAY_VERSION, "planners": {}}
    labels = sorted({r.planner for r in oracle} | {f.planner for f in flips})
    for label in labels:
        rows = [r for r in oracle if r.planner == label]
        mine = [f for f in flips if f.planner == label]
        n = len(rows)
        part: dict[str, Any] = {"n": n}
        for what in ("decision", "cooperation", "task", "target"):
            part[f"logged_{what}"] = [sum(r.logged_agrees[what] for r in rows), n]
            part[f"oracle_{what}"] = [sum(r.oracle_agrees[what] for r in rows), n]
        part["reproduced"] = [sum(r.reproduced for r in rows), n]
        part["flips"] = len(mine)
        part["flips_editable"] = sum(1 for f in mine if f.edits)
        part["flips_resolved"] = sum(1 for f in mine if f.resolved)
        by_cause: dict[str, list[int]] = {}
        for f in mine:
            c = by_cause.setdefault(f.deductive, [0, 0])
            c[0] += f.resolved
            c[1] += 1
        part["resolved_by_deductive_cause"] = by_cause
        out["planners"][label] = part
    out["oracle"] = [r.to_json() for r in oracle]
    out["flips"] = [f.to_json() for f in flips]
    return out


def to_markdown(summary: Mapping[str, Any]) -> str:
    lines = ["# Interventional replay", "",
             "Oracle: every trial re-planned on the ground-truth FACTs (same planner, seed, rules, gates). "
             "Counterfactual: each cooperation flip re-planned with the suspected `occluded` FACT edited.", ""]
    head = "| planner | N | DA logged | DA oracle | CDA logged | CDA oracle | reproduced | flips | edited | resolved |"
    lines += [head, "|" + "---|" * 10]
    for label, p in summary["planners"].items():
        lines.append("| " + " | ".join([
            label, str(p["n"]), _rate(*p["logged_decision"]), _rate(*p["oracle_decision"]),
            _rate(*p["logged_cooperation"]), _rate(*p["oracle_cooperation"]), _rate(*p["reproduced"]),
            str(p["flips"]), str(p["flips_editable"]), _rate(p["flips_resolved"], p["flips"])]) + " |")
    if summary["flips"]:
        lines += ["", "## Flips", "",
                  "| trial | kind | deductive cause | observed cause | edit | re-planned | resolved |",
                  "|---|---|---|---|---|---|---|"]
        for f in summary["flips"]:
            rp = f["replanned"]
            lines.append("| " + " | ".join([
                f["trial_id"], "MC" if f["kind"] == "missed" else "UCM", f["deductive_cause"],
                f["observed_cause"] or "–", "; ".join(f["edits"]) or "nothing to edit",
                "–" if rp is None else f"{rp[0]} {rp[2]} coop {rp[1]}", "yes" if f["resolved"] else "no"]) + " |")
    return "\n".join(lines) + "\n"


def replay_run(run_dir: str | Path, out: str | Path | None = None, oracle: bool = True,
               counterfactual: bool = True, planners: Sequence[str] = ()) -> dict[str, Any]:
    """Replay a campaign folder; writes ``replay.json`` and ``replay.md`` into ``out``
    (default ``RUN_DIR/replay``)."""
    from agrilogic.eval.campaign import LOG_NAME, TrialLog, _write_json, record_key
    from agrilogic.eval.campaign_log import load_campaign

    root = Path(run_dir)
    path = root / LOG_NAME if root.is_dir() else root
    load_campaign(path)  # refuses a damaged or inconsistent log with file:line
    records = [r for r in TrialLog(path).records() if not planners or record_key(r)[1] in planners]
    if not records:
        raise InputError(str(path), "no records to replay" + (f" for {', '.join(planners)}" if planners else ""))
    rows = oracle_replay(records) if oracle else []
    flips = counterfactual_replay(records) if counterfactual else []
    summary = summarise(rows, flips)
    target = Path(out) if out else (root if root.is_dir() else root.parent) / "replay"
    target.mkdir(parents=True, exist_ok=True)
    _write_json(target / "replay.json", summary)
    (target / "replay.md").write_text(to_markdown(summary), encoding="utf-8")
    summary["written"] = [str(target / "replay.json"), str(target / "replay.md")]
    return summary


__all__ = ["FlipRow", "OracleRow", "Replanner", "counterfactual_replay", "edit_scene", "edited_facts",
           "oracle_replay", "replay_run", "summarise", "suspected_edits", "to_markdown"]
