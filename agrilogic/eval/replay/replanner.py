"""Re-planning a logged trial: the record's planner, decoding, rules, gates and seed on a given
scene graph, and the decision's agreement with the reference.

Both replays (:mod:`agrilogic.eval.replay.oracle`, :mod:`agrilogic.eval.replay.counterfactual`)
re-plan from the scene graphs logged in each record (no simulation, no execution), so a re-plan
on the logged admitted FACTs gives back the logged decision (checked, and reported as
``reproduced``).

The motion gate is used as in the campaign (``--arms robot``: the gate of the logged robot
model, seeded with the trial's seed, screening the scene the FACTs came from), because the
solver and language-model planners re-plan around infeasible steps; with ``--arms proxy``
the proxy's reach check stands in, as it did in the campaign.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping

from agrilogic.confidence import assess
from agrilogic.errors import InputError
from agrilogic.eval.records.labels import shown
from agrilogic.eval.records.log import truth_target
from agrilogic.eval.records.trial_json import PlanJson, ReferenceJson, SceneGraphJson, TrialJson
from agrilogic.eval.trial.motion_check import Screening
from agrilogic.eval.trial.planning import plan_trial
from agrilogic.eval.trial.resources import Modules, robot_arms, rules_and_verifier
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig
from agrilogic.facts import FactSet, build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.jsonio import JsonObject
from agrilogic.scene import scene_from_json
from agrilogic.sim.render import check_resolution

#: (task, cooperation, target id) of a plan; (None, False, None) when there is none.
Decision = tuple[str | None, bool, int | None]
#: A decision as JSON (``replay.json``): [task, cooperation, target id].
DecisionJson = list[str | bool | int | None]


def decision_of(plan: PlanJson | JsonObject | None) -> Decision:
    """The decision of a logged plan or a re-planned one (a plan's ``target_id`` is an integer or null)."""
    if plan is None:
        return None, False, None
    target = plan["target_id"]
    return str(plan["task"]), bool(plan["cooperation"]), target if isinstance(target, int) else None


def agrees(decision: Decision, ref: ReferenceJson,
            truth: Mapping[str, str] | None = None) -> dict[str, bool]:
    """Agreement with the reference; ``truth`` maps a perceived target id to its ground-truth id."""
    task, coop, raw_target = decision
    target, ref_target = truth_target(raw_target, truth), truth_target(ref["target_id"])
    return {"task": task == ref["task"], "cooperation": coop == bool(ref["cooperation"]),
            "target": task is not None and target == ref_target,
            "decision": task == ref["task"] and coop == bool(ref["cooperation"]) and task is not None
            and target == ref_target}


def _trial_config(record: TrialJson) -> TrialConfig:
    """The record's trial options, each of the kind the campaign writes.

    Raises:
        InputError: a hand-edited option of the wrong kind or range (``width: "abc"``, ``-5``).
    """
    where = f"record {shown(record.get('trial_id'))[:60]}: config"
    try:
        cfg = _read_config(record)
        check_resolution(cfg.width, cfg.height)
    except InputError as exc:
        raise InputError(where, exc.problem) from None
    except (TypeError, ValueError, AttributeError, OverflowError) as exc:
        raise InputError(where, f"not what a campaign writes ({shown(exc)[:160]})") from None
    return cfg


def _read_config(record: TrialJson) -> TrialConfig:
    cfg = record["config"]
    gates = cfg.get("gates") or {}
    return TrialConfig(perception=str(cfg.get("perception", "gt")), mix=cfg.get("mix"),
                       width=int(cfg.get("width", 320)), height=int(cfg.get("height", 180)),
                       arms=str(cfg.get("arms", "proxy")), robot=cfg.get("robot_path"),
                       tau_det=float(gates.get("tau_det", 0.05)), k_rel=int(gates.get("k_rel", 100)),
                       constants=tuple(f"{k}={v}" for k, v in (cfg.get("constants") or {}).items()),
                       rules=tuple(cfg.get("rules") or ()), confidence=str(cfg.get("confidence", "off")),
                       # logs written before the clearing push used Eq. (27), and before the
                       # tilted tool orientations only the camera-facing one (motion/tilt.py)
                       push_direction=str(cfg.get("push_direction", "paper")),
                       tool_tilts_deg=tuple(float(x) for x in cfg.get("tool_tilts_deg") or ()))


def _planner_spec(record: TrialJson) -> PlannerSpec:
    cfg = record["config"]
    return PlannerSpec(str(cfg["planner"]), cfg.get("decoding"), dict(cfg.get("llm") or {}))


class Replanner:
    """Re-plans a record's trial on a given scene graph with the record's planner and seed."""

    def __init__(self, record: TrialJson) -> None:
        self.record = record
        self.cfg = _trial_config(record)
        self.spec = _planner_spec(record)
        self.seed = int(record["seed"])
        self.rules, self.verifier = rules_and_verifier(self.cfg)
        arms = (robot_arms(self.cfg.robot, self.cfg.push_direction, self.cfg.tool_tilts_deg)
                if self.cfg.arms == "robot" else None)
        self.gate = dataclasses.replace(arms.gate, seed=self.seed) if arms is not None else None

    def facts(self, scene: SceneGraphJson, k_rel: int | None = None) -> FactSet:
        gates = AdmissionConfig(self.cfg.tau_det, k_rel if k_rel is not None else self.cfg.effective_k_rel)
        return build_facts(scene_from_json(dict(scene), str(scene.get("scene_id", "scene"))), gates)

    def plan(self, facts: FactSet, scene: SceneGraphJson) -> PlanJson | None:
        """The accepted plan (feasible by the campaign's screening), or None (also when the
        campaign's ``--confidence`` check withholds it: re-observe)."""
        screening = Screening(self.gate, scene_from_json(dict(scene), str(scene.get("scene_id", "scene"))))
        mode = self.cfg.confidence
        d = plan_trial(self.spec, mode, self.seed, facts, self.rules, self.verifier, screening, Modules())
        if d.plan is not None and mode != "off":
            feasible = not any(v.is_error for v in screening.violations(d.plan))
            conf = assess(mode, self.spec.name, self.rules, facts, d.plan, feasible, d.plan_json)
            if conf is not None and conf.withheld:
                return None
        return d.plan_json


def admitted_scene(record: TrialJson) -> SceneGraphJson:
    scene = record.get("scene") or {}
    return scene.get("predicted") or scene["ground_truth"]
