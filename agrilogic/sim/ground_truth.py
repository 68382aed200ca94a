"""Ground-truth scene graph, in the core scene format, from what the camera sees.

Objects are the parts with at least ``min_visible_px`` visible pixels. Each gets its
box from the visible mask, its colour attribute (fruit only), ``depth`` (metres along
the optical axis at the box centre: the depth pixel there if it shows the object,
else the median depth of the object's visible mask) and ``center_3d`` by Eq. (24).

Relations, all subject-centric and geometric (thresholds in :class:`GTConfig`):

* ``<i occluded j>``: the share of i's full projected mask (rendered with nothing else
  in the scene) that shows j in the actual image is at least ``occluded_min_fraction``.
  Only something in front can show where i would be, so the occluder is always j.
* ``<i in_front_of j>``: the full masks overlap and, on the overlap, i is seen over j
  more often than j over i (the z-buffer's depth order), on at least
  ``in_front_min_px`` pixels.
* ``<i attached_to j>``: j is i's parent in the plant tree (fruit -> pedicel,
  pedicel -> stem, leaf -> stem), both visible.
* ``<i near j>``: the 3-D surface distance between the two organs (current poses)
  is at most ``near_max_m``; emitted in both directions.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any, NotRequired, TypedDict

import numpy as np

from agrilogic.errors import SceneError
from agrilogic.sim.mjcf import CompiledScene
from agrilogic.sim.render import Observation, SceneRenderer
from motion.camera import back_project

PREDICATE_ORDER = ("attached_to", "occluded", "in_front_of", "near")


@dataclass(frozen=True)
class GTConfig:
    """Thresholds of the geometric relations (defaults used for every bundle)."""

    occluded_min_fraction: float = 0.10
    in_front_min_px: int = 4
    near_max_m: float = 0.04
    min_visible_px_per_megapixel: float = 120.0  # 110 px at 1280x720, 28 px at 640x360

    def min_visible_px(self, width: int, height: int) -> int:
        return max(4, int(round(self.min_visible_px_per_megapixel * width * height / 1e6)))


def graph_records(graph: Mapping[str, object], key: str) -> list[dict[str, Any]]:
    """A scene graph's ``objects`` or ``relations`` (``key``): its list of JSON objects.

    Raises KeyError when ``key`` is missing and SceneError when it is not a list.
    """
    records = graph[key]
    if not isinstance(records, list):
        raise SceneError(f"scene graph {key!r}", f"must be a list, got {type(records).__name__}")
    return records


def graph_block(graph: Mapping[str, object], key: str) -> dict[str, Any]:
    """A scene graph's JSON-object block ``key`` (``camera``, ``sim``).

    Raises KeyError when ``key`` is missing and SceneError when it is not an object.
    """
    block = graph[key]
    if not isinstance(block, dict):
        raise SceneError(f"scene graph {key!r}", f"must be an object, got {type(block).__name__}")
    return block


def _spheres(scene: CompiledScene, data: object, pid: int) -> np.ndarray:
    """Sphere cover (N, 4: centre xyz, radius) of a part's geoms at the current pose."""
    import mujoco

    model = scene.model
    out = []
    for g in np.flatnonzero(scene.geom_part[:-1] == pid):
        c = np.asarray(data.geom_xpos[g])  # type: ignore[attr-defined]
        size = model.geom_size[g]  # type: ignore[attr-defined]
        kind = model.geom_type[g]  # type: ignore[attr-defined]
        if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
            axis = np.asarray(data.geom_xmat[g]).reshape(3, 3)[:, 2]  # type: ignore[attr-defined]
            n = max(2, int(2 * size[1] / 0.01) + 1)
            for t in np.linspace(-size[1], size[1], n):
                out.append([*(c + t * axis), size[0]])
        elif kind == mujoco.mjtGeom.mjGEOM_ELLIPSOID:
            axis = np.asarray(data.geom_xmat[g]).reshape(3, 3)[:, 0]  # type: ignore[attr-defined]
            for t in (-0.6, 0.0, 0.6):
                out.append([*(c + t * size[0] * axis), size[1]])
        else:
            out.append([*c, size[0]])
    return np.asarray(out, dtype=float)


def _surface_distance(a: np.ndarray, b: np.ndarray) -> float:
    d = np.linalg.norm(a[:, None, :3] - b[None, :, :3], axis=2) - a[:, None, 3] - b[None, :, 3]
    return float(max(0.0, d.min()))


class GroundTruthGraph(TypedDict):
    """The simulator's ground-truth scene graph: the core scene format plus the simulator's extras
    (per object ``depth``, ``center_3d``, ``visible_fraction``, ``hidden_by``, ``sim_part``, ``plant``),
    as a bundle's scene.json and a trial record's ``scene.ground_truth`` keep it. Where a plan's scene
    is handed on it is an admitted :class:`agrilogic.scene.Scene` (agrilogic/sim/executable.py
    ``look_scene``)."""

    scene_id: str
    image: str
    camera: dict[str, Any]
    objects: list[dict[str, Any]]
    relations: list[dict[str, Any]]
    gt_config: dict[str, float]  # the GTConfig thresholds it was built with
    sim: NotRequired[dict[str, Any]]  # how to regenerate the scene (agrilogic/sim/bundle.py)


def build_scene_graph(
    scene: CompiledScene,
    data: object,
    obs: Observation,
    full: dict[int, np.ndarray],
    mask_scale: int,
    scene_id: str,
    config: GTConfig = GTConfig(),
) -> GroundTruthGraph:
    """The core-format scene dict (plus ``visible_fraction``/``sim_part`` extras)."""
    canopy = scene.canopy
    inst = obs.instance
    k = obs.intrinsics
    min_px = config.min_visible_px(k.width, k.height)
    ids, counts = np.unique(inst[inst > 0], return_counts=True)
    visible = [int(p) for p, c in zip(ids, counts, strict=True) if c >= min_px]
    gt_id = {pid: n + 1 for n, pid in enumerate(visible)}
    s = mask_scale
    some = next(iter(full.values())) if full else np.zeros((k.height // s, k.width // s), bool)
    low = inst[: some.shape[0] * s : s, : some.shape[1] * s : s]
    objects, relations = [], []
    area = {}
    hidden_by: dict[int, dict[int, int]] = {}
    for pid in visible:
        fm = full.get(pid, low == pid) | (low == pid)
        area[pid] = int(fm.sum())
        shown, cnt = np.unique(low[fm], return_counts=True)
        hidden_by[pid] = {int(j): int(c) for j, c in zip(shown, cnt, strict=True)
                          if j != pid and j in gt_id}
    for pid in visible:
        part = canopy.part(pid)
        vs, us = np.nonzero(inst == pid)
        box = [float(us.min()), float(vs.min()), float(us.max() + 1), float(vs.max() + 1)]
        uc, vc = (box[0] + box[2]) / 2, (box[1] + box[3]) / 2
        iu, iv = min(int(uc), k.width - 1), min(int(vc), k.height - 1)
        if inst[iv, iu] == pid and obs.depth_m[iv, iu] > 0:
            depth = float(obs.depth_m[iv, iu])
        else:
            depth = float(np.median(obs.depth_m[vs, us]))
        vis_low = int((low == pid).sum())
        objects.append({
            "id": gt_id[pid], "class": part.kind, "bbox": [round(b, 1) for b in box],
            "score": 1.0, "attributes": [part.colour] if part.kind == "fruit" else [],
            "depth": round(depth, 4),
            "center_3d": [round(float(x), 4) for x in back_project(uc, vc, depth, k)],
            "visible_fraction": round(vis_low / max(1, area[pid]), 4),
            "hidden_by": {str(gt_id[j]): round(c / max(1, area[pid]), 4)
                          for j, c in sorted(hidden_by[pid].items())},
            "sim_part": pid, "plant": part.plant,
        })

    def rel(i: int, pred: str, j: int) -> None:
        relations.append({"subject": gt_id[i], "predicate": pred, "object": gt_id[j],
                          "score": 1.0})

    for pid in visible:
        parent = canopy.part(pid).parent_id
        if parent in gt_id:
            rel(pid, "attached_to", parent)
        for j, c in sorted(hidden_by[pid].items()):
            if c / max(1, area[pid]) >= config.occluded_min_fraction:
                rel(pid, "occluded", j)
    for a, i in enumerate(visible):
        for j in visible[a + 1:]:
            i_over_j = hidden_by[j].get(i, 0)  # pixels where i shows over j
            j_over_i = hidden_by[i].get(j, 0)
            if max(i_over_j, j_over_i) >= config.in_front_min_px and i_over_j != j_over_i:
                rel(*((i, "in_front_of", j) if i_over_j > j_over_i else (j, "in_front_of", i)))
    spheres = {pid: _spheres(scene, data, pid) for pid in visible}
    for a in range(len(visible)):
        for b in range(a + 1, len(visible)):
            i, j = visible[a], visible[b]
            if _surface_distance(spheres[i], spheres[j]) <= config.near_max_m:
                rel(i, "near", j)
                rel(j, "near", i)
    relations = _dedupe(relations)
    t = obs.T_base_camera
    camera = {"width": k.width, "height": k.height, "fx": round(k.fx, 4), "fy": round(k.fy, 4),
              "cx": k.cx, "cy": k.cy,
              "T_base_camera": [[round(float(x), 6) for x in row] for row in t]}
    return {"scene_id": scene_id, "image": "rgb.png", "camera": camera, "objects": objects,
            "relations": relations, "gt_config": asdict(config)}


def _dedupe(relations: list[dict[str, object]]) -> list[dict[str, object]]:
    seen: dict[tuple[object, ...], dict[str, object]] = {}
    for r in relations:
        seen.setdefault((r["subject"], r["predicate"], r["object"]), r)
    return sorted(seen.values(), key=lambda r: (PREDICATE_ORDER.index(str(r["predicate"])),
                                                r["subject"], r["object"]))


def observe_scene(renderer: SceneRenderer, data: object, scene_id: str,
                  config: GTConfig = GTConfig()) -> tuple[Observation, GroundTruthGraph]:
    """Render one frame and its ground-truth scene graph (re-observation uses this too)."""
    obs = renderer.observe(data)
    ids, counts = np.unique(obs.instance[obs.instance > 0], return_counts=True)
    min_px = config.min_visible_px(obs.intrinsics.width, obs.intrinsics.height)
    visible = [int(p) for p, c in zip(ids, counts, strict=True) if c >= min_px]
    full = renderer.full_masks(data, visible)
    graph = build_scene_graph(renderer.scene, data, obs, full, renderer.mask_scale, scene_id,
                              config)
    return obs, graph
