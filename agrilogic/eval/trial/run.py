"""One closed-loop trial (Section 4.1): observe -> perception -> FACTs -> plan -> verify/repair
-> feasibility -> execute or abort -> one record per planner.

:func:`run_trial` is what every executor runs (in this process, in a worker process or on a
Ray worker). It builds the simulated scene once and runs every requested planner on the same
observation and the same admitted FACTs (paired comparison), resetting the simulation between
executions. Each planner gives one JSON record in the shape of
``agrilogic/schemas/trial.schema.json``; nothing is written here (the campaign writes).

Deterministic per trial seed: the canopy, the perception noise, the language model's sampling
(the KV cache is cleared before each decision), the motion gate's restarts and the simulation
all draw from :attr:`TrialSpec.seed`. Only the fields in :data:`~agrilogic.eval.records.log.TIMING_KEYS` (wall times,
memory) differ between two runs of the same trial.

The Table 4 flags (PSR, CAS, FnE, HR) are defined in docs/evaluation.md; FnE screens a
candidate the logic gate rejected too, so it is a measurement, not "nobody looked".
"""

from __future__ import annotations

import dataclasses
import io
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from agrilogic.atomic import write_atomic
from agrilogic.eval.records.log import occluded_by_flexible
from agrilogic.eval.records.log_writer import disk_errors
from agrilogic.eval.trial.counterfactual import add_no_push
from agrilogic.eval.trial.decide import decide
from agrilogic.eval.trial.decide import validity_flags as validity_flags  # re-exported (tests import it here)
from agrilogic.eval.trial.look import PerceivedLook
from agrilogic.eval.trial.motion_check import Screening
from agrilogic.eval.trial.observe import observe, perceive
from agrilogic.eval.trial.resources import Modules, robot_arms, rules_and_verifier, sgg_predictor
from agrilogic.eval.trial.second_view import SecondView, take_second_view
from agrilogic.eval.trial.spec import (
    GT_K_REL,
    SCHEMA_VERSION,
    TRIALS_DIR,
    PlannerSpec,
    TrialConfig,
    TrialSpec,
    parse_perception,
    trial_id,
)
from agrilogic.facts import build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.plan import Plan
from agrilogic.planners.rules import RulePlanner
from agrilogic.ros.trial_bag import joints_while
from agrilogic.scene import Scene, scene_from_json
from agrilogic.sim.bundle import SimScene
from agrilogic.sim.execute import ExecConfig, execute_plan
from agrilogic.sim.gl import check_mujoco_gl
from agrilogic.sim.push_loop import LoopConfig
from agrilogic.sim.revise import loop_config


# ---------------------------------------------------------------------------------------------
# Flags, evidence, execution
# ---------------------------------------------------------------------------------------------
def _reset(sim: Any) -> None:
    """Back to the state the scene was observed in (fresh MjData, arms at home)."""
    import mujoco  # optional (the sim extra): a trial only resets a scene it has rendered

    model, data = sim.compiled.model, sim.data
    mujoco.mj_resetData(model, data)
    robot = getattr(sim.compiled, "robot", None)
    if robot is not None and sim.compiled.arms == "robot":
        robot.apply_home(model, data)
    mujoco.mj_forward(model, data)


def _execute(sim: SimScene, plan: Plan, scene: Scene, screening: Screening | None, config: ExecConfig,
             real_ids: set[int], modules: Modules, loop: LoopConfig | None = None,
             written: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Run an accepted, feasible plan in the simulation; the executor acts on ``scene``, the
    perceived scene the plan's ids refer to (the simulation's own ground truth is not touched).
    ``written``: the plan as the record keeps it (``plan_executed`` keeps its keys)."""
    if plan.task == "idle" or not plan.actions:
        return {"executed": True, "success": True, "abort_reason": None, "exec_time_s": 0.0,
                "effect": "idle: nothing to execute", "safety_events": [], "outcome": "success_safe"}
    _reset(sim)
    with modules.timed("execute"):
        gate = screening if (screening is not None and screening.gate is not None) else None
        outcome = execute_plan(sim, plan, config, gate=gate, loop=loop, scene=scene)
    events = [{"t_s": round(max(0.0, e.time_s), 3), "kind": e.kind,
               "detail": f"{e.arm} arm{' ' + e.link if e.link else ''} on part {e.part_id}: {e.force_n:.2f} N"}
              for e in outcome.events]
    out: dict[str, Any] = {"outcome": outcome.outcome, "mode": outcome.mode,
                           "visible_fraction_before": outcome.visible_fraction_before,
                           "visible_fraction_after": outcome.visible_fraction_after,
                           "arm_sides": dict(outcome.arm_sides), "mirrored": outcome.mirrored,
                           # agrilogic/sim/access.py; records without it used "visible_fraction"
                           "success_rule": outcome.success_rule,
                           "success_visible_fraction_rule": outcome.success_visible_fraction_rule,
                           "access": None if outcome.access is None else outcome.access.to_json(),
                           # agrilogic/sim/push_loop.py: every push measured, the loop's looks and revisions
                           "success_push_gain_rule": outcome.success_push_gain_rule,
                           "success_approach_access_rule": outcome.success_approach_access_rule,
                           "pushes": list(outcome.pushes), "loop": outcome.loop,
                           "actions": [{"index": a.index, "primitive": a.primitive, "arm": a.arm,
                                        "side": a.side, "object_id": a.object_id, "reached": a.reached,
                                        "error_m": round(a.error_m, 4), "orientation": a.orientation,
                                        "push_direction": a.push_direction} for a in outcome.actions]}
    if outcome.aborted:  # the validity gate passed, so this is the physical layer's refusal
        out.update(executed=False, success=False, abort_reason="infeasible", exec_time_s=None,
                   effect=None, safety_events=[], reasons=list(outcome.abort_reasons))
        return out
    if outcome.loop_reasons:  # the closed loop stopped before the approach
        out["reasons"] = list(outcome.loop_reasons)
    if outcome.loop is not None and outcome.loop.get("revisions"):
        executed = dataclasses.replace(plan, actions=outcome.executed_actions).to_json()
        out["plan_executed"] = {**(written or executed), "actions": executed["actions"]}
    target = plan.target_id
    real = target is None or target in real_ids
    success = bool(outcome.success and real)
    if not real:
        effect = f"approached object {target}, which does not exist (a false detection)"
    elif outcome.visible_fraction_after is not None:
        effect = (f"occluder pushed: target visible {outcome.visible_fraction_before:.2f} -> "
                  f"{outcome.visible_fraction_after:.2f}"
                  + ("" if outcome.success else " (not cleared)"))
    elif outcome.loop_reasons:
        effect = outcome.loop_reasons[0]
    else:
        effect = "access pose reached" if outcome.success else "access pose missed"
    out.update(executed=True, success=success, abort_reason=None, exec_time_s=round(outcome.time_s, 3),
               effect=effect, safety_events=events)
    return out


def _reference(labels: Mapping[str, Any]) -> dict[str, Any]:
    target = labels.get("target_id")
    return {"task": str(labels["task"]), "cooperation": bool(labels["cooperation"]),
            "target_id": None if target is None else int(target), "rule": str(labels.get("rule", "")),
            # the cooperation label (agrilogic/sim/labels.py): "access" (the approach alone has no
            # access), with the older "occlusion" reading beside it; records without it: "occlusion"
            "cooperation_rule": str(labels.get("cooperation_rule", "occlusion")),
            "cooperation_occlusion": bool(labels.get("cooperation_occlusion", labels["cooperation"])),
            "approach_access": labels.get("approach_access"),
            "matches_scenario": bool(labels.get("matches_scenario", True)),
            # Section 4.2 feasibility (agrilogic/sim/labels.py): did the reference plan pass
            # the motion gate, after how many ranked candidates and canopy re-draws
            "feasible": labels.get("reference_feasible"),
            "candidates_tried": int(labels.get("candidates_tried", 0)),
            "redraws": int(labels.get("redraws", 0)),
            "redraws_infeasible": int(labels.get("redraws_infeasible", 0)),
            # cart placement (agrilogic/sim/placement.py): the kept stop (null = the default)
            # and how many stops were tried over all variants
            "placement": labels.get("placement"),
            "placements_tried": int(labels.get("placements_tried", 0)),
            # every canopy variant drawn: why it was not kept ("" = kept) and the cart stops
            # tried for it, each with why it was not kept (agrilogic/eval/trial/observe.py)
            "draws": list(labels.get("draws", []))}


# ---------------------------------------------------------------------------------------------
# The trial
# ---------------------------------------------------------------------------------------------
def run_trial(spec: TrialSpec, cfg: TrialConfig, planners: Sequence[PlannerSpec],
              run_dir: str | Path | None = None) -> list[dict[str, Any]]:
    """Run one trial for every planner in ``planners``; returns one record per planner.

    ``run_dir``: where the trial's image is written (``trials/<pair>/rgb.png``); None skips it.

    Raises:
        MujocoGLError: ``MUJOCO_GL`` names no back-end MuJoCo knows (checked before MuJoCo is imported).
    """
    check_mujoco_gl()

    t_start = time.perf_counter()
    shared = Modules()
    arms = (robot_arms(cfg.robot, cfg.push_direction, cfg.tool_tilts_deg) if cfg.arms == "robot"
            else None)
    kind, arg, _ = parse_perception(cfg.perception)
    if kind == "sgg":  # load torch before the first EGL render: the other order crashes torchvision
        with shared.timed("sgg_load"):
            sgg_predictor(str(arg), cfg.gates)
    with shared.timed("render"):
        sim = observe(spec, cfg, arms)
    try:
        image_rel: str | None = None
        image_path: Path | None = None
        folder: Path | None = None  # the trial's folder: its images (the first view, later looks)
        folder_rel: str | None = None
        if run_dir is not None:
            folder, folder_rel = Path(run_dir) / TRIALS_DIR / spec.pair_id, f"{TRIALS_DIR}/{spec.pair_id}"
            image_path = folder / "rgb.png"
            with disk_errors(folder, "write the trial's image"):  # a read-only or full run directory: one line
                folder.mkdir(parents=True, exist_ok=True)
                if not image_path.exists():
                    from PIL import Image  # Pillow is optional (the sim extra): imported where a trial renders

                    png = io.BytesIO()
                    Image.fromarray(sim.obs.rgb).save(png, format="PNG")
                    write_atomic(image_path, png.getvalue())
            image_rel = f"{TRIALS_DIR}/{spec.pair_id}/rgb.png"
        gt_graph = sim.graph
        with shared.timed("sgg"):
            predicted = perceive(cfg, spec, sim, image_path)
        rules, verifier = rules_and_verifier(cfg)
        exec_config = ExecConfig(rules=rules)  # the simulator asks the rules the plans are verified with
        with shared.timed("facts"):
            gt_facts = build_facts(scene_from_json(gt_graph, str(gt_graph["scene_id"])),
                                   AdmissionConfig(k_rel=GT_K_REL))
            scene_json = predicted if predicted is not None else gt_graph
            scene = scene_from_json(scene_json, str(scene_json["scene_id"]))  # the planners' scene, typed once
            admitted = build_facts(scene, AdmissionConfig(cfg.tau_det, cfg.effective_k_rel))
        with shared.timed("baseline"):
            trace, baseline_plan = RulePlanner(rules, verifier).decide(admitted)
        baseline = {"planner": "rules", "task": trace.task, "cooperation": bool(baseline_plan.cooperation),
                    "target_id": baseline_plan.target_id}
        gt_atoms, admitted_atoms = list(gt_facts.atoms()), list(admitted.atoms())
        real_ids = ({int(o["id"]) for o in gt_graph["objects"]} if predicted is None
                    else {int(o["id"]) for o in predicted["objects"] if "gt_id" in o})
        reference = _reference(sim.labels)
        first_view = (scene_json, scene, admitted, admitted_atoms, real_ids)
        second: SecondView | None = None  # --second-view (agrilogic/eval/trial/second_view.py)
        records = []
        joints: dict[str, Any] = {}  # --bag: each planner's arm joints while its plan ran
        for pspec in planners:
            t_planner = time.perf_counter()
            modules = shared.copy()
            scene_json, scene, admitted, admitted_atoms, real_ids = first_view
            made = decide(pspec, cfg, spec.seed, admitted, scene, rules, verifier, exec_config, arms, modules,
                          baseline=(trace, baseline_plan))  # Algorithm 1 solved once per trial
            second_json: dict[str, Any] | None = None
            if cfg.second_view and made.confidence is not None and made.confidence.withheld:
                # --second-view: look again from an offset camera, fuse the two graphs, plan again
                first_conf = made.confidence
                with modules.timed("second_view"):
                    if second is None:  # once per trial, of the scene as observed
                        _reset(sim)
                        second = take_second_view(sim, cfg, spec.seed, scene_json, first_conf.uncertain_facts,
                                                  folder, folder_rel)
                    scene_json, admitted, real_ids = dict(second.scene), second.admitted, set(second.real_ids)
                    scene = scene_from_json(scene_json, str(scene_json["scene_id"]))
                    admitted_atoms = list(admitted.atoms())
                    made = decide(pspec, cfg, spec.seed, admitted, scene, rules, verifier, exec_config, arms,
                                  modules)
                second_json = {**second.to_json(), "first": first_conf.to_json(),
                               "outcome": None if made.confidence is None else made.confidence.outcome}
            screening, decision, feasibility, flags = made.screening, made.decision, made.feasibility, made.flags
            conf, plan = made.confidence, made.plan_json  # the record's form (made.plan: the typed Plan)
            execution: dict[str, Any]
            if plan is None:
                stage = decision.failure.stage if decision.failure is not None else None
                execution = {"executed": False, "success": False,
                             "abort_reason": "infeasible" if stage == "feasibility" else "invalid_plan",
                             "exec_time_s": None, "effect": None, "safety_events": []}
            elif not feasibility["feasible"]:
                execution = {"executed": False, "success": False, "abort_reason": "infeasible",
                             "exec_time_s": None, "effect": None, "safety_events": []}
            elif conf is not None and conf.withheld:  # re-observe: the plan is not released
                execution = {"executed": False, "success": False, "abort_reason": None, "exec_time_s": None,
                             "effect": "re-observe: the decision rests on uncertain FACTs "
                                       + ", ".join(conf.uncertain_facts), "safety_events": []}
                plan = None
            elif not cfg.execute:
                execution = {"executed": False, "success": False, "abort_reason": None, "exec_time_s": None,
                             "effect": None, "safety_events": [], "skipped": True}
            else:
                typed = made.plan  # the verifier's typed plan (``plan``: the record's written form of it)
                assert typed is not None  # a plan_json is always the form of a typed plan
                perceived = screening.scene  # the scene the plan was made and screened on, typed once
                loop = loop_config(cfg.loop, cfg.max_pushes, cfg.rules, cfg.constants, admitted, typed,
                                   cfg.at_max_pushes)
                if cfg.loop == "closed" and kind == "sgg" and typed.target_id is not None:
                    # the robot's own look after a push: the model on the new frame (agrilogic/eval/trial/look.py)
                    loop = dataclasses.replace(loop, look=PerceivedLook(cfg, spec.seed, scene_json, typed.target_id,
                                                                        rules, folder, pspec.label, folder_rel))
                with joints_while(sim, cfg.bag) as recorder:  # --bag: the arms' joints while the plan runs
                    execution = _execute(sim, typed, perceived, screening, exec_config, real_ids, modules, loop,
                                         written=plan)
                joints[pspec.label] = recorder
                # the approach alone, in a copy of the scene (agrilogic/eval/trial/counterfactual.py)
                execution = add_no_push(execution, sim, typed, perceived, screening, exec_config, modules)
            evidence_target = (plan["target_id"] if plan is not None and plan["cooperation"]
                               else reference["target_id"])
            config = {**pspec.to_json(), "perception": cfg.perception, "mix": cfg.mix,
                      "scenario": spec.scenario, "pair": spec.pair_id, "index": spec.index,
                      "max_repairs": int(pspec.llm.get("max_repairs", 3)) if pspec.name == "llm" else 0,
                      "gates": cfg.gates, "constants": dict(c.split("=", 1) for c in cfg.constants if "=" in c),
                      "arms": cfg.arms, "robot": arms.label if arms is not None else None,
                      "robot_path": cfg.robot, "rules": list(cfg.rules),
                      "width": cfg.width, "height": cfg.height, "execute": cfg.execute,
                      "confidence": cfg.confidence, "push_direction": cfg.push_direction,
                      "loop": cfg.loop, "max_pushes": cfg.max_pushes,
                      **({"at_max_pushes": cfg.at_max_pushes} if cfg.at_max_pushes != "stop" else {}),
                      "tool_tilts_deg": arms and list(arms.gate.config.tool_tilts_deg),
                      "variant": int(gt_graph["sim"]["variant"])}
            record: dict[str, Any] = {
                "schema_version": SCHEMA_VERSION,
                "trial_id": trial_id(spec.pair_id, pspec.label),
                "seed": int(spec.seed),
                "config": config,
                "scene": {"scene_id": str(gt_graph["scene_id"]), "image": image_rel, "depth": None,
                          "ground_truth": gt_graph, "predicted": predicted},
                "facts": {"ground_truth": gt_atoms, "admitted": admitted_atoms, "gates": admitted.gates.to_json()},
                "reference": reference,
                "attempts": decision.attempts_json(),
                "plan": plan,
                "failure": None if decision.failure is None else decision.failure.to_json(),
                "feasibility": feasibility,
                "execution": execution,
                "flags": flags,
                "baseline": baseline,
                "planner_extra": dict(decision.extra),
            }
            if conf is not None:
                record["confidence"] = conf.to_json()
            if second_json is not None:  # planned on the fused scene: its ids are the plan's
                record["second_view"] = second_json
                record["scene"]["predicted"] = scene_json
            if evidence_target is not None:
                record["occlusion_evidence"] = {
                    "ground_truth": occluded_by_flexible(gt_atoms, int(evidence_target), rules),
                    "admitted": occluded_by_flexible(admitted_atoms, int(evidence_target), rules)}
            shared_s = sum(m["latency_s"] for m in shared.modules.values())
            record["timing"] = {"total_s": round(shared_s + time.perf_counter() - t_planner, 6),
                                "modules": modules.modules, "wall_s": round(time.perf_counter() - t_start, 6)}
            records.append(record)
        if cfg.bag and image_path is not None:  # --bag: the trial as ROS 2 recordings, trials/<pair>/bag/
            from agrilogic.ros.trial_bag import write_trial_bags

            write_trial_bags(image_path.parent, sim.obs.rgb, sim.obs.depth_m, gt_graph["camera"], first_view[0],
                             first_view[2].to_asp(), records, joints)
        return records
    finally:
        sim.close()
