"""Observe and perceive one trial: build and render the simulated canopy, then turn the
observation into a scene graph (ground truth, the perception error model, or a trained model)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from agrilogic.errors import InputError
from agrilogic.eval.trial_resources import _predictor
from agrilogic.eval.trial_spec import TrialConfig, TrialSpec, parse_perception


# ---------------------------------------------------------------------------------------------
# Observation and perception
# ---------------------------------------------------------------------------------------------
def observe(spec: TrialSpec, cfg: TrialConfig, arms: Any | None) -> Any:
    """The trial's live scene: the first canopy variant whose labels match the scenario and
    (with the robot) whose reference decision passes the motion gate; ``labels["redraws"]``
    counts the variants drawn before it."""
    from agrilogic.sim.bundle import build_scene
    from agrilogic.sim.canopy import get_scenario

    intended = get_scenario(spec.scenario).intended
    scene, infeasible = None, 0
    for variant in range(max(1, cfg.max_variants)):
        if scene is not None:
            infeasible += scene.labels.get("reference_feasible") is False
            scene.close()
        scene = build_scene(spec.seed, spec.scenario, cfg.width, cfg.height, variant,
                            arms=cfg.arms, robot=arms.mjcf if arms is not None else None,
                            gate=arms.gate if arms is not None else None)
        if (scene.labels["task"], scene.labels["cooperation"]) == intended and \
                scene.labels.get("reference_feasible") is not False:
            break
    assert scene is not None
    scene.labels["matches_scenario"] = (scene.labels["task"], scene.labels["cooperation"]) == intended
    scene.labels["redraws"] = int(scene.canopy.variant)
    scene.labels["redraws_infeasible"] = int(infeasible)
    return scene


def _camera_point(obj: dict[str, Any], camera: Mapping[str, Any], depth_m: Any, fallback_m: float) -> None:
    """Give a perceived object the depth and ``center_3d`` the motion layer reads (Eq. 24)."""
    from motion.depth import box_median_depth

    x1, y1, x2, y2 = (float(v) for v in obj["bbox"])
    z = box_median_depth(depth_m, (x1, y1, x2, y2))
    if not math.isfinite(z) or z <= 0:
        z = fallback_m
    u, v = 0.5 * (x1 + x2), 0.5 * (y1 + y2)
    fx, fy, cx, cy = (float(camera[k]) for k in ("fx", "fy", "cx", "cy"))
    obj["depth"] = round(z, 4)
    obj["center_3d"] = [round((u - cx) / fx * z, 4), round((v - cy) / fy * z, 4), round(z, 4)]


def perceive(cfg: TrialConfig, spec: TrialSpec, sim: Any, image_path: Path | None) -> dict[str, Any] | None:
    """The perception module's scene graph (None for ``gt``: the planner reads the ground truth).

    Objects are placed from the rendered depth image (box median), so the motion layer and
    the executor act on what was perceived, not on the truth.
    """
    import numpy as np

    kind, arg, scale = parse_perception(cfg.perception)
    if kind == "gt":
        return None
    gt = sim.graph
    if kind == "noise":
        from perception.errors import perturb_scene, preset, scale_relations

        model = preset(str(arg))
        if scale != 1.0:
            model = scale_relations(model, scale)
        raw = perturb_scene(gt, model, spec.seed).to_json()
    else:
        if image_path is None:
            raise InputError("--perception", "sgg perception needs the trial image on disk")
        raw = _predictor(str(arg), cfg.gates).scene(image_path, scene_id=str(gt["scene_id"]))
        raw.pop("depth_image", None)
    depth = np.asarray(sim.obs.depth_m, dtype=np.float64)
    valid = depth[depth > 0]
    fallback = float(np.median(valid)) if valid.size else 0.5
    camera = gt["camera"]
    raw["camera"] = camera
    raw.setdefault("image", gt.get("image"))
    by_id = {int(o["id"]): o for o in gt["objects"]}
    matches = (_match_by_id(raw["objects"], by_id) if kind == "noise"
               else _match_by_iou(raw["objects"], gt["objects"]))
    for obj in raw["objects"]:
        _camera_point(obj, camera, depth, fallback)
        truth = matches.get(int(obj["id"]))
        if truth is not None:  # the simulated part it shows: the executor measures visibility on it
            obj["gt_id"] = int(truth["id"])
            obj["sim_part"] = truth["sim_part"]
            obj["visible_fraction"] = truth["visible_fraction"]
        else:  # a false detection: nothing in the simulation behind it
            obj["sim_part"] = None
            obj["visible_fraction"] = 0.0
    return raw


def _match_by_id(objects: Sequence[Mapping[str, Any]], by_id: Mapping[int, Any]) -> dict[int, Any]:
    """The error model keeps the ids of surviving ground-truth objects (false ones get new ids)."""
    return {int(o["id"]): by_id[int(o["id"])] for o in objects if int(o["id"]) in by_id}


def _iou(a: Sequence[float], b: Sequence[float]) -> float:
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def _match_by_iou(objects: Sequence[Mapping[str, Any]], truth: Sequence[Mapping[str, Any]],
                  min_iou: float = 0.5) -> dict[int, Any]:
    """Greedy one-to-one matching of detections to ground-truth objects, best IoU first."""
    pairs = sorted(((_iou(o["bbox"], t["bbox"]), int(o["id"]), int(t["id"])) for o in objects for t in truth),
                   key=lambda x: (-x[0], x[1], x[2]))
    by_id = {int(t["id"]): t for t in truth}
    used_o: set[int] = set()
    used_t: set[int] = set()
    out: dict[int, Any] = {}
    for iou, oid, tid in pairs:
        if iou < min_iou:
            break
        if oid in used_o or tid in used_t:
            continue
        used_o.add(oid)
        used_t.add(tid)
        out[oid] = by_id[tid]
    return out
