"""One closed-loop trial (Section 4.1): observe -> perception -> FACTs -> plan -> verify/repair
-> feasibility -> execute or abort -> one record per planner.

:func:`run_trial` is what every executor runs (in this process, in a worker process or on a
Ray worker). It builds the simulated scene once and runs every requested planner on the same
observation and the same admitted FACTs (paired comparison), resetting the simulation between
executions. Each planner gives one record, a typed
:class:`~agrilogic.eval.records.trial_json.TrialJson` built block by block
(:class:`~agrilogic.eval.trial.record_build.RecordParts`) in the shape of
``agrilogic/schemas/trial.schema.json``; nothing is written here (the campaign schema-checks and writes).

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
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, cast

from agrilogic.atomic import write_atomic
from agrilogic.eval.records.log_writer import disk_errors
from agrilogic.eval.records.trial_json import (
    BaselineJson,
    ExecutionJson,
    SceneGraphJson,
    SecondViewBlockJson,
    TrialJson,
)
from agrilogic.eval.trial.decide import decide
from agrilogic.eval.trial.decide import validity_flags as validity_flags  # re-exported (tests import it here)
from agrilogic.eval.trial.execution import executed, not_executed, reset, with_no_push
from agrilogic.eval.trial.look import PerceivedLook
from agrilogic.eval.trial.observe import observe, perceive
from agrilogic.eval.trial.record_build import RecordParts, config_json, evidence_json, reference_json
from agrilogic.eval.trial.resources import Modules, robot_arms, rules_and_verifier, sgg_predictor
from agrilogic.eval.trial.second_view import SecondView, take_second_view
from agrilogic.eval.trial.spec import GT_K_REL, TRIALS_DIR, PlannerSpec, TrialConfig, TrialSpec, parse_perception
from agrilogic.facts import build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.planners.rules import RulePlanner
from agrilogic.ros.trial_bag import joints_while
from agrilogic.scene import scene_from_json
from agrilogic.sim.execute import ExecConfig
from agrilogic.sim.gl import check_mujoco_gl
from agrilogic.sim.revise import loop_config

if TYPE_CHECKING:
    from agrilogic.ros.sim_bag import JointRecorder


# ---------------------------------------------------------------------------------------------
# The trial
# ---------------------------------------------------------------------------------------------
def run_trial(spec: TrialSpec, cfg: TrialConfig, planners: Sequence[PlannerSpec],
              run_dir: str | Path | None = None) -> list[TrialJson]:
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
        second: SecondView | None = None  # --second-view (agrilogic/eval/trial/second_view.py)
        always = cfg.second_view and cfg.second_view_when == "always"
        if always:  # look twice before anything decides: the fused scene is the planners' from here on
            with shared.timed("second_view"):
                reset(sim)  # the scene as observed, as the withheld view below takes it
                second = take_second_view(sim, cfg, spec.seed, scene_json, (), folder, folder_rel)
                scene_json, admitted = dict(second.scene), second.admitted
                scene = scene_from_json(scene_json, str(scene_json["scene_id"]))
        with shared.timed("baseline"):
            trace, baseline_plan = RulePlanner(rules, verifier).decide(admitted)
        baseline: BaselineJson = {"planner": "rules", "task": trace.task,
                                  "cooperation": bool(baseline_plan.cooperation), "target_id": baseline_plan.target_id}
        gt_atoms, admitted_atoms = list(gt_facts.atoms()), list(admitted.atoms())
        real_ids = ({int(o["id"]) for o in gt_graph["objects"]} if predicted is None
                    else set(second.real_ids) if second is not None
                    else {int(o["id"]) for o in predicted["objects"] if "gt_id" in o})
        reference = reference_json(sim.labels)
        # what every planner plans on: the first view, or (--second-view always) the fused scene
        observed = (scene_json, scene, admitted, admitted_atoms, real_ids)
        records: list[TrialJson] = []
        joints: dict[str, JointRecorder | None] = {}  # --bag: each planner's arm joints while its plan ran
        for pspec in planners:
            t_planner = time.perf_counter()
            modules = shared.copy()
            scene_json, scene, admitted, admitted_atoms, real_ids = observed
            made = decide(pspec, cfg, spec.seed, admitted, scene, rules, verifier, exec_config, arms, modules,
                          baseline=(trace, baseline_plan))  # Algorithm 1 solved once per trial
            second_json: SecondViewBlockJson | None = None
            if always:
                assert second is not None  # taken above, before anything decided
                second_json = {**second.to_json(), "first": None,
                               "outcome": None if made.confidence is None else made.confidence.outcome}
            elif cfg.second_view and made.confidence is not None and made.confidence.withheld:
                # --second-view: look again from an offset camera, fuse the two graphs, plan again
                first_conf = made.confidence
                with modules.timed("second_view"):
                    if second is None:  # once per trial, of the scene as observed
                        reset(sim)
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
            execution: ExecutionJson
            if plan is None:
                stage = decision.failure.stage if decision.failure is not None else None
                execution = not_executed("infeasible" if stage == "feasibility" else "invalid_plan")
            elif not feasibility["feasible"]:
                execution = not_executed("infeasible")
            elif conf is not None and conf.withheld:  # re-observe: the plan is not released
                execution = not_executed(effect="re-observe: the decision rests on uncertain FACTs "
                                                + ", ".join(conf.uncertain_facts))
                plan = None
            elif not cfg.execute:
                execution = not_executed(skipped=True)
            else:
                typed = made.plan  # the verifier's typed plan (``plan``: the record's written form of it)
                assert typed is not None  # a plan_json is always the form of a typed plan
                perceived = screening.scene  # the scene the plan was made and screened on, typed once
                loop = loop_config(cfg.loop, cfg.max_pushes, cfg.rules, cfg.constants, admitted, typed,
                                   cfg.at_max_pushes, cfg.aim)
                if cfg.loop == "closed" and kind == "sgg" and typed.target_id is not None:
                    # the robot's own look after a push: the model on the new frame (agrilogic/eval/trial/look.py)
                    loop = dataclasses.replace(loop, look=PerceivedLook(cfg, spec.seed, scene_json, typed.target_id,
                                                                        rules, folder, pspec.label, folder_rel))
                with joints_while(sim, cfg.bag) as recorder:  # --bag: the arms' joints while the plan runs
                    execution = executed(sim, typed, perceived, screening, exec_config, real_ids, modules, loop,
                                         written=plan)
                joints[pspec.label] = recorder
                # the approach alone, in a copy of the scene (agrilogic/eval/trial/counterfactual.py)
                execution = with_no_push(execution, sim, typed, perceived, screening, exec_config, modules)
            # the scene graphs as the simulator and perception made them (SceneGraphJson: the schema's
            # reading of both); planned on the fused scene, ``predicted`` is that scene (its ids are the plan's)
            shown = cast("SceneGraphJson | None", scene_json if second_json is not None else predicted)
            target = plan["target_id"] if plan is not None and plan["cooperation"] else reference["target_id"]
            evidence = evidence_json(target, gt_atoms, admitted_atoms, rules)
            shared_s = sum(m["latency_s"] for m in shared.modules.values())
            record = RecordParts(
                spec=spec, label=pspec.label,
                config=config_json(pspec, cfg, spec, arms, int(gt_graph["sim"]["variant"])),
                scene={"scene_id": str(gt_graph["scene_id"]), "image": image_rel, "depth": None,
                       "ground_truth": cast("SceneGraphJson", gt_graph), "predicted": shown},
                facts={"ground_truth": gt_atoms, "admitted": admitted_atoms, "gates": admitted.gates.to_json()},
                reference=reference, decision=decision, plan=plan, feasibility=feasibility, execution=execution,
                flags=flags, baseline=baseline, confidence=conf, second_view=second_json,
                occlusion_evidence=evidence,
                timing={"total_s": round(shared_s + time.perf_counter() - t_planner, 6), "modules": modules.modules,
                        "wall_s": round(time.perf_counter() - t_start, 6)}).to_json()
            records.append(record)
        if cfg.bag and image_path is not None:  # --bag: the trial as ROS 2 recordings, trials/<pair>/bag/
            from agrilogic.ros.trial_bag import write_trial_bags

            write_trial_bags(image_path.parent, sim.obs.rgb, sim.obs.depth_m, gt_graph["camera"], observed[0],
                             observed[2].to_asp(), records, joints)
        return records
    finally:
        sim.close()
