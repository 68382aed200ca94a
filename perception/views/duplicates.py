"""One fruit seen twice: a first-view detection that stood at its occluder's depth.

The fusion (:func:`perception.views.fuse.fuse_views`) matches the two views' objects by 3-D
position. A fruit that a leaf half hides is often boxed in the first view together with part of
that leaf, and its depth is then the leaf's: its centre lies several centimetres in front of the
fruit. The second camera sees more of the fruit, measures its depth right, and the fusion finds no
first-view fruit within the match radius, so it adds the fruit again. The FACTs then hold two fruits
for one tomato. The planner may choose the first-view one, whose relations were measured at the
leaf's depth and carry no ``occluded``, and approach without the push the fruit needs.

:func:`seen_twice` finds such pairs in the first image: an added fruit whose carried box overlaps a
first-view fruit's box (IoU at least :data:`SAME_BOX_IOU`), where the first-view fruit lies nearer
than the added one by more than :data:`NEARER_M` and a detected leaf over its box lies within
:data:`LEAF_DEPTH_M` of its depth (the first view's depth there is the leaf's). A fruit really in
front of a hidden one has a depth of its own, not a leaf's.

numpy only; the inputs are not changed.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from typing import TypedDict

import numpy as np

from perception.boxes import iou_matrix

#: The keys :func:`seen_twice` reads of a fused scene's object (it has others; ``class`` is a keyword).
DepthObjectJson = TypedDict("DepthObjectJson", {"id": int, "class": str, "bbox": list[float], "depth": float | None},
                            total=False)

#: The least IoU of the added fruit's carried box with the first-view fruit's box (one place in the image).
SAME_BOX_IOU = 0.5
#: The first-view fruit lies nearer than the added one by more than this [m]: a fruit's radius and more.
NEARER_M = 0.03
#: A detected leaf over the first-view fruit's box lies within this of its depth [m]: its depth is the
#: leaf's (a leaf's depth is its box median; a tilted leaf spans a few centimetres).
LEAF_DEPTH_M = 0.03


def _placed(o: DepthObjectJson) -> tuple[int, str, list[float], float] | None:
    """(id, class, box, depth [m]) of an object with a usable box and depth, else None."""
    box, depth = o.get("bbox"), o.get("depth")
    if not (isinstance(box, list) and len(box) == 4) or depth is None:
        return None
    b, z = [float(v) for v in box], float(depth)
    if not (all(np.isfinite(b)) and np.isfinite(z) and z > 0.0):
        return None
    return int(o.get("id", -1)), str(o.get("class", "")), b, z


def seen_twice(objects: Sequence[DepthObjectJson], added: Collection[int]) -> list[tuple[int, int]]:
    """(first-view fruit id, added fruit id) for every added fruit that is a first-view fruit seen
    at its occluder's depth (module docstring); each first-view fruit at most once, best overlap first.

    Args:
        objects: the fused scene's objects (boxes in the first image, ``depth`` [m]).
        added: ids of the objects only the second view saw.
    """
    new = {int(i) for i in added}
    placed = [p for p in (_placed(o) for o in objects) if p is not None]
    adds = [p for p in placed if p[1] == "fruit" and p[0] in new]
    firsts = [p for p in placed if p[1] == "fruit" and p[0] not in new]
    leaves = [p for p in placed if p[1] == "leaf" and p[0] not in new]
    if not adds or not firsts or not leaves:
        return []
    same_place = iou_matrix(np.array([p[2] for p in adds]), np.array([p[2] for p in firsts]))
    z_first = np.array([p[3] for p in firsts])
    # a first-view fruit at a leaf's depth: a detected leaf over its box within LEAF_DEPTH_M of it
    over = iou_matrix(np.array([p[2] for p in leaves]), np.array([p[2] for p in firsts])) > 0.0
    z_leaf = np.array([p[3] for p in leaves])
    at_leaf = (over & (np.abs(z_leaf[:, None] - z_first[None, :]) <= LEAF_DEPTH_M)).any(axis=0)
    candidates = [(float(same_place[i, j]), firsts[j][0], f[0])
                  for i, f in enumerate(adds) for j in range(len(firsts))
                  if same_place[i, j] >= SAME_BOX_IOU and f[3] - z_first[j] > NEARER_M and at_leaf[j]]
    out: list[tuple[int, int]] = []
    used: set[int] = set()
    for _, g_id, f_id in sorted(candidates, key=lambda c: (-c[0], c[1], c[2])):
        if g_id not in used and f_id not in used:
            used.update((g_id, f_id))
            out.append((g_id, f_id))
    return sorted(out)


__all__ = ["LEAF_DEPTH_M", "NEARER_M", "SAME_BOX_IOU", "DepthObjectJson", "seen_twice"]
