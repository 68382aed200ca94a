"""A perceived scene graph grounded in the simulation it was perceived in.

A perception module (the error model, or a trained scene-graph model from the rendered image)
gives objects with boxes but no 3-D position and no link to the simulated parts. To plan with
the motion layer and execute in the simulator, each perceived object gets its depth and
``center_3d`` from the rendered depth image (motion/depth.py:box_depth, Eq. 24 back-projected), and is matched
to the ground-truth object it shows (by id for the error model, which keeps the ids of
surviving objects; else greedily one-to-one by IoU >= 0.5), whose ``sim_part`` and
``visible_fraction`` the executor reads. A false detection has no simulated part behind it.
The campaign (``agrilogic.eval.trial.observe``) and ``agrilogic sim run --scene`` use it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from motion.depth import box_depth


def ground_perceived(raw: dict[str, Any], gt: Mapping[str, Any], depth_m: Any, by_id: bool = False
                     ) -> dict[str, Any]:
    """``raw`` (a perceived core scene, changed in place and returned) placed in the simulation.

    Args:
        raw: the perceived scene (core format).
        gt: the simulation's ground-truth graph (objects with ``sim_part``, and its ``camera``).
        depth_m: the rendered depth image [m] (H, W).
        by_id: match objects by id (the error model) instead of by IoU (a trained model).
    """
    depth = np.asarray(depth_m, dtype=np.float64)
    valid = depth[depth > 0]
    fallback = float(np.median(valid)) if valid.size else 0.5
    camera = gt["camera"]
    raw["camera"] = camera
    raw.setdefault("image", gt.get("image"))
    truth_by_id = {int(o["id"]): o for o in gt["objects"]}
    matches = (_match_by_id(raw["objects"], truth_by_id) if by_id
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


def _camera_point(obj: dict[str, Any], camera: Mapping[str, Any], depth_m: Any, fallback_m: float) -> None:
    """Give a perceived object the depth and ``center_3d`` the motion layer reads (Eq. 24)."""
    x1, y1, x2, y2 = (float(v) for v in obj["bbox"])
    z = box_depth(depth_m, (x1, y1, x2, y2), str(obj.get("class", "")))
    if not math.isfinite(z) or z <= 0:
        z = fallback_m
    u, v = 0.5 * (x1 + x2), 0.5 * (y1 + y2)
    fx, fy, cx, cy = (float(camera[k]) for k in ("fx", "fy", "cx", "cy"))
    obj["depth"] = round(z, 4)
    obj["center_3d"] = [round((u - cx) / fx * z, 4), round((v - cy) / fy * z, 4), round(z, 4)]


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
