"""Two views of one scene, fused by 3-D position (a second look when unsure).

Each view is a perceived core scene whose objects carry ``center_3d`` (metres, that view's
optical frame, from its depth image: Eq. 24) and whose ``camera`` block carries the view's
intrinsics and ``T_base_camera`` (Eq. 25). An object of one view is the same as an object of the
other when their classes agree and their centres, both in the base frame B, lie within the
class's :data:`MATCH_M` (greedy, nearest pair first, one-to-one).

* :func:`align_view`: the second view under the first view's ids: a matched object takes the id
  it has in the first view, an unmatched one a new id above all of the first view's; geometry,
  camera and relations stay the second view's (what it saw, in the first view's names).
* :func:`fuse_views`: the first view's scene (its camera, its ids) with the second's evidence
  added: a matched object keeps the larger detection score; an object only the second view saw
  is added under its new id, its centre and box expressed in the first camera (the box's corners
  back-projected at its depth, carried to the first camera, projected again: Eqs. 24-25 and their
  inverse; dropped when its centre falls outside the first image); the relations of both views,
  one per (subject, predicate, object), with the larger score. A second view adds evidence and
  never removes any: every relation of the first view stays, at least as high. With
  ``second_relations="added"`` the second view's relations are kept only where they name an object
  it added: among the objects both views saw, a view-dependent relation (``occluded``,
  ``in_front_of``) seen from another camera is not a fact of the first view's, and the first view's
  relations stand alone; ``add_classes`` limits what it may add (``campaign --second-view always``
  adds fruits only, agrilogic/eval/trial/second_view.py).
* :func:`with_unseen`: a view plus the objects of an earlier one it did not see (their earlier
  geometry, no relations), so that a plan naming them can still be screened.

Pure functions on JSON-like mappings; the inputs are not changed.
"""

from __future__ import annotations

import copy
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, NotRequired, TypedDict

import numpy as np

from agrilogic.jsonio import JsonObject
from agrilogic.scene import CameraJson

#: The largest distance [m] between two views' centres of one object, by class: a fruit's centre
#: moves little between views (its box median depth); a leaf's or a stem's box centre shifts with
#: the part of it in view.
MATCH_M: Mapping[str, float] = MappingProxyType({"fruit": 0.05, "pedicel": 0.03, "leaf": 0.08, "stem": 0.08})
RELATION_KEYS = ("subject", "predicate", "object")


class RelationJson(TypedDict):
    """A relation of a scene's JSON as the fusion writes it (``score`` when the view gave one)."""

    subject: int
    predicate: str
    object: int
    score: NotRequired[float]


@dataclass(frozen=True)
class Fusion:
    """A fused scene and how it was made.

    Attributes:
        scene: the fused core scene (the first view's camera and ids).
        matched: (second-view id, first-view id, distance [m]) of every object seen in both.
        added: (second-view id, fused id) of every object only the second view saw.
        dropped: second-view ids left out (no centre, outside the first image, or of a class not added).
    """

    scene: Mapping[str, Any]
    matched: tuple[tuple[int, int, float], ...]
    added: tuple[tuple[int, int], ...]
    dropped: tuple[int, ...]

    def to_json(self) -> JsonObject:
        """The provenance (not the scene): what matched, what was added, what was left out."""
        return {"matched": [{"second": s, "first": f, "distance_m": round(d, 4)} for s, f, d in self.matched],
                "added": [{"second": s, "fused": f} for s, f in self.added], "dropped": list(self.dropped)}


def _T(scene: Mapping[str, Any]) -> np.ndarray:
    return np.asarray(scene["camera"]["T_base_camera"], dtype=np.float64)


def base_points(scene: Mapping[str, Any]) -> dict[int, np.ndarray]:
    """Each object's centre in B [m] (Eq. 25: p^B = T_BC p^C); objects without ``center_3d`` are left out."""
    t = _T(scene)
    return {int(o["id"]): t[:3, :3] @ np.asarray(o["center_3d"], dtype=np.float64) + t[:3, 3]
            for o in scene["objects"] if o.get("center_3d") is not None}


def match_objects(first: Mapping[str, Any], second: Mapping[str, Any],
                  match_m: Mapping[str, float] = MATCH_M) -> dict[int, tuple[int, float]]:
    """second id -> (first id, distance [m]): same class, centres in B within ``match_m[class]``,
    nearest pair first, one-to-one."""
    p1, p2 = base_points(first), base_points(second)
    cls1 = {int(o["id"]): str(o["class"]) for o in first["objects"]}
    cls2 = {int(o["id"]): str(o["class"]) for o in second["objects"]}
    pairs = sorted((float(np.linalg.norm(p2[j] - p1[i])), j, i) for j in p2 for i in p1
                   if cls1[i] == cls2[j])
    out: dict[int, tuple[int, float]] = {}
    used: set[int] = set()
    for d, j, i in pairs:
        if j in out or i in used or d > match_m.get(cls2[j], 0.0):
            continue
        out[j] = (i, d)
        used.add(i)
    return out


def _names(first: Mapping[str, Any], second: Mapping[str, Any],
           matches: Mapping[int, tuple[int, float]]) -> dict[int, int]:
    """second id -> its id under the first view's names (new ids above all of the first's)."""
    nxt = max([int(o["id"]) for o in first["objects"]], default=-1) + 1
    names: dict[int, int] = {}
    for o in sorted(second["objects"], key=lambda o: int(o["id"])):
        j = int(o["id"])
        if j in matches:
            names[j] = matches[j][0]
        else:
            names[j], nxt = nxt, nxt + 1
    return names


def _relations(scene: Mapping[str, Any], names: Mapping[int, int] | None = None) -> list[RelationJson]:
    out: list[RelationJson] = []
    for r in scene.get("relations") or []:
        s, o = int(r["subject"]), int(r["object"])
        if names is not None:
            if s not in names or o not in names:
                continue
            s, o = names[s], names[o]
        rel: RelationJson = {"subject": s, "predicate": str(r["predicate"]), "object": o}
        if r.get("score") is not None:
            rel["score"] = float(r["score"])
        out.append(rel)
    return out


def align_view(first: Mapping[str, Any], second: Mapping[str, Any],
               match_m: Mapping[str, float] = MATCH_M) -> tuple[dict[str, Any], dict[int, tuple[int, float]]]:
    """The second view under the first view's ids (module docstring), and the matches
    (second id -> (first id, distance [m]))."""
    matches = match_objects(first, second, match_m)
    names = _names(first, second, matches)
    out = copy.deepcopy(dict(second))
    for o in out["objects"]:
        o["id"] = names[int(o["id"])]
    out["relations"] = _relations(second, names)
    return out, matches


class PlacedObjectJson(TypedDict):
    """The keys :func:`moved_object` reads of an object (its other keys are copied as they are)."""

    bbox: list[float]
    center_3d: list[float]


def moved_object(obj: PlacedObjectJson, src: CameraJson, dst: CameraJson) -> dict[str, object] | None:
    """``obj`` of the view with camera ``src`` expressed in camera ``dst`` (both ``camera``
    blocks): centre and depth moved (Eq. 25 and its inverse), box corners back-projected at the
    object's depth (Eq. 24), moved and projected, clipped to ``dst``'s image. None when the centre
    lies behind ``dst`` or outside its image."""
    t_src, t_dst = (np.asarray(c["T_base_camera"], dtype=np.float64) for c in (src, dst))
    to_dst = np.linalg.inv(t_dst) @ t_src
    c = to_dst[:3, :3] @ np.asarray(obj["center_3d"], dtype=np.float64) + to_dst[:3, 3]
    fx, fy, cx, cy = (float(dst[k]) for k in ("fx", "fy", "cx", "cy"))
    w, h = float(dst.get("width", 2 * cx + 1)), float(dst.get("height", 2 * cy + 1))
    u, v = fx * c[0] / c[2] + cx if c[2] > 0 else -1.0, fy * c[1] / c[2] + cy if c[2] > 0 else -1.0
    if c[2] <= 0 or not (0.0 <= u <= w - 1 and 0.0 <= v <= h - 1):
        return None
    z = float(obj["center_3d"][2])
    sfx, sfy, scx, scy = (float(src[k]) for k in ("fx", "fy", "cx", "cy"))
    x1, y1, x2, y2 = (float(b) for b in obj["bbox"])
    corners = np.array([[(x - scx) / sfx * z, (y - scy) / sfy * z, z] for x in (x1, x2) for y in (y1, y2)])
    q = corners @ to_dst[:3, :3].T + to_dst[:3, 3]
    us, vs = fx * q[:, 0] / q[:, 2] + cx, fy * q[:, 1] / q[:, 2] + cy
    box = [max(0.0, float(us.min())), max(0.0, float(vs.min())), min(w - 1, float(us.max())),
           min(h - 1, float(vs.max()))]
    if not (box[2] > box[0] and box[3] > box[1]):
        return None
    out = copy.deepcopy(dict(obj))
    out["center_3d"] = [round(float(x), 4) for x in c]
    out["depth"] = round(float(c[2]), 4)
    out["bbox"] = [round(b, 2) for b in box]
    return out


def _union(relations: Sequence[RelationJson]) -> list[RelationJson]:
    """One relation per (subject, predicate, object), the larger score (none given = 1)."""
    best: dict[tuple[int, str, int], RelationJson] = {}
    for r in relations:
        key = (r["subject"], r["predicate"], r["object"])  # RELATION_KEYS
        if key not in best or float(r.get("score", 1.0)) > float(best[key].get("score", 1.0)):
            best[key] = r.copy()
    return list(best.values())


#: Which of the second view's relations the fusion keeps: every one, or those naming an added object.
SECOND_RELATIONS = ("all", "added")


def fuse_views(first: Mapping[str, Any], second: Mapping[str, Any],
               match_m: Mapping[str, float] = MATCH_M, second_relations: str = "all",
               add_classes: Collection[str] | None = None) -> Fusion:
    """The first view with the second's evidence added (module docstring). ``add_classes``: the
    classes an object only the second view saw may be added as (None: every class); the others are
    dropped.

    Raises:
        ValueError: ``second_relations`` is not one of :data:`SECOND_RELATIONS`.
    """
    if second_relations not in SECOND_RELATIONS:
        raise ValueError(f"second_relations: {second_relations!r} is not one of {', '.join(SECOND_RELATIONS)}")
    matches = match_objects(first, second, match_m)
    names = _names(first, second, matches)
    fused = copy.deepcopy(dict(first))
    by_id = {int(o["id"]): o for o in fused["objects"]}
    added: list[tuple[int, int]] = []
    dropped: list[int] = []
    for o2 in sorted(second["objects"], key=lambda o: int(o["id"])):
        j = int(o2["id"])
        if j in matches:  # seen in both: the first view's object, with the larger score
            o1 = by_id[matches[j][0]]
            if o2.get("score") is not None:
                o1["score"] = max(float(o1.get("score", 0.0)), float(o2["score"]))
            continue
        if add_classes is not None and o2.get("class") not in add_classes:
            dropped.append(j)
            continue
        moved = moved_object(o2, second["camera"], first["camera"]) if o2.get("center_3d") is not None else None
        if moved is None:
            dropped.append(j)
            continue
        moved["id"] = names[j]
        fused["objects"].append(moved)
        added.append((j, names[j]))
    kept = {n for j, n in names.items() if j not in dropped}
    second_rel = [r for r in _relations(second, names) if r["subject"] in kept and r["object"] in kept]
    if second_relations == "added":
        new = {n for _, n in added}
        second_rel = [r for r in second_rel if r["subject"] in new or r["object"] in new]
    fused["relations"] = _union([*_relations(first), *second_rel])
    return Fusion(fused, tuple((j, i, d) for j, (i, d) in sorted(matches.items())), tuple(added), tuple(dropped))


def with_unseen(view: Mapping[str, Any], earlier: Mapping[str, Any]) -> dict[str, object]:
    """``view`` (already under ``earlier``'s ids, :func:`align_view`) plus ``earlier``'s objects it
    does not hold, moved into its camera (:func:`moved_object`; kept as they were when they fall
    outside it), without relations."""
    out = copy.deepcopy(dict(view))
    have = {int(o["id"]) for o in out["objects"]}
    for o in earlier["objects"]:
        if int(o["id"]) in have:
            continue
        moved = moved_object(o, earlier["camera"], view["camera"]) if o.get("center_3d") is not None else None
        out["objects"].append(moved if moved is not None else copy.deepcopy(dict(o)))
    return out


__all__ = ["MATCH_M", "SECOND_RELATIONS", "Fusion", "align_view", "base_points", "fuse_views", "match_objects",
           "moved_object", "with_unseen"]
