"""A perceived scene graph grounded in the simulation it was perceived in.

A perception module (the error model, or a trained scene-graph model from the rendered image)
gives objects with boxes but no 3-D position and no link to the simulated parts. To plan with
the motion layer and execute in the simulator, each perceived object gets its depth and
``center_3d`` from the rendered depth image (motion/depth.py:scene_depths, Eq. 24 back-projected), and is matched
to the ground-truth object it shows (by id for the error model, which keeps the ids of
surviving objects; else greedily one-to-one by IoU >= 0.5), whose ``sim_part`` and
``visible_fraction`` the executor reads. A false detection has no simulated part behind it.
The campaign (``agrilogic.eval.trial.observe``) and ``agrilogic sim run --scene`` use it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import NotRequired, TypedDict, cast

import numpy as np
from numpy.typing import ArrayLike

from agrilogic.jsonio import JsonObject, JsonValue
from motion.depth import scene_depths

#: One perceived object as the simulator hands it on: the core object's keys (``class`` is a keyword,
#: hence the functional form) and the keys :func:`ground_perceived` adds (``depth``, ``center_3d``,
#: ``sim_part``, ``visible_fraction``, and ``gt_id`` where a simulated part is behind it).
PerceivedObject = TypedDict("PerceivedObject", {
    "id": int, "class": str, "bbox": list[float], "score": NotRequired[float],
    "attributes": NotRequired[list[str]], "depth": float, "center_3d": list[float],
    "sim_part": int | None, "visible_fraction": float, "gt_id": NotRequired[int],
})


class PerceivedScene(TypedDict):
    """A perceived core scene placed in the simulation (the JSON :func:`ground_perceived` returns): the
    core scene's keys, the simulation's ``camera``, and its objects as :data:`PerceivedObject`. Extra keys
    of the core scene (its extras) travel on untouched, in their order."""

    scene_id: NotRequired[str]
    image: str | None
    camera: dict[str, JsonValue]
    objects: list[PerceivedObject]
    relations: NotRequired[list[JsonObject]]


class _TruthObject(TypedDict):
    """What the matching reads of a ground-truth object (a :class:`GroundTruthGraph`'s objects)."""

    id: int
    bbox: list[float]
    sim_part: int
    visible_fraction: float


def ground_perceived(raw: dict[str, object], gt: Mapping[str, object], depth_m: ArrayLike, by_id: bool = False
                     ) -> PerceivedScene:
    """``raw`` (a perceived core scene, changed in place and returned) placed in the simulation.

    Args:
        raw: the perceived scene (core format, checked: ``Scene.to_json`` or a predictor's admitted scene,
            so each object has its ``id`` and ``bbox``).
        gt: the simulation's ground-truth graph (objects with ``sim_part``, and its ``camera``).
        depth_m: the rendered depth image [m] (H, W).
        by_id: match objects by id (the error model) instead of by IoU (a trained model).
    """
    depth = np.asarray(depth_m, dtype=np.float64)
    valid = depth[depth > 0]
    fallback = float(np.median(valid)) if valid.size else 0.5
    # the simulator's ground truth and a checked core scene: the keys read here are there (a KeyError if not)
    camera = cast("dict[str, JsonValue]", gt["camera"])
    truth = cast("list[_TruthObject]", gt["objects"])
    scene = cast("PerceivedScene", raw)
    scene["camera"] = camera
    scene.setdefault("image", cast("str | None", gt.get("image")))
    truth_by_id = {int(o["id"]): o for o in truth}
    matches = (_match_by_id(scene["objects"], truth_by_id) if by_id
               else _match_by_iou(scene["objects"], truth))
    boxes = [cast("tuple[float, float, float, float]", tuple(float(v) for v in o["bbox"])) for o in scene["objects"]]
    depths = scene_depths(depth, boxes, [str(o.get("class", "")) for o in scene["objects"]])
    for obj, z in zip(scene["objects"], depths, strict=True):
        _camera_point(obj, camera, z, fallback)
        shown = matches.get(int(obj["id"]))
        if shown is not None:  # the simulated part it shows: the executor measures visibility on it
            obj["gt_id"] = int(shown["id"])
            obj["sim_part"] = shown["sim_part"]
            obj["visible_fraction"] = shown["visible_fraction"]
        else:  # a false detection: nothing in the simulation behind it
            obj["sim_part"] = None
            obj["visible_fraction"] = 0.0
    return scene


def _camera_point(obj: PerceivedObject, camera: Mapping[str, JsonValue], z: float, fallback_m: float) -> None:
    """Give a perceived object its depth ``z`` [m] (motion/depth.py:scene_depths) and the ``center_3d``
    the motion layer reads (Eq. 24)."""
    x1, y1, x2, y2 = (float(v) for v in obj["bbox"])
    if not math.isfinite(z) or z <= 0:
        z = fallback_m
    u, v = 0.5 * (x1 + x2), 0.5 * (y1 + y2)
    fx, fy, cx, cy = (float(cast("float", camera[k])) for k in ("fx", "fy", "cx", "cy"))
    obj["depth"] = round(z, 4)
    obj["center_3d"] = [round((u - cx) / fx * z, 4), round((v - cy) / fy * z, 4), round(z, 4)]


def _match_by_id(objects: Sequence[PerceivedObject], by_id: Mapping[int, _TruthObject]) -> dict[int, _TruthObject]:
    """The error model keeps the ids of surviving ground-truth objects (false ones get new ids)."""
    return {int(o["id"]): by_id[int(o["id"])] for o in objects if int(o["id"]) in by_id}


def _iou(a: Sequence[float], b: Sequence[float]) -> float:
    ix = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    iy = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    inter = ix * iy
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def _match_by_iou(objects: Sequence[PerceivedObject], truth: Sequence[_TruthObject],
                  min_iou: float = 0.5) -> dict[int, _TruthObject]:
    """Greedy one-to-one matching of detections to ground-truth objects, best IoU first."""
    pairs = sorted(((_iou(o["bbox"], t["bbox"]), int(o["id"]), int(t["id"])) for o in objects for t in truth),
                   key=lambda x: (-x[0], x[1], x[2]))
    by_id = {int(t["id"]): t for t in truth}
    used_o: set[int] = set()
    used_t: set[int] = set()
    out: dict[int, _TruthObject] = {}
    for iou, oid, tid in pairs:
        if iou < min_iou:
            break
        if oid in used_o or tid in used_t:
            continue
        used_o.add(oid)
        used_t.add(tid)
        out[oid] = by_id[tid]
    return out
