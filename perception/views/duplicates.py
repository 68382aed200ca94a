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

from collections.abc import Collection, Mapping, Sequence
from typing import Any

import numpy as np

#: The least IoU of the added fruit's carried box with the first-view fruit's box (one place in the image).
SAME_BOX_IOU = 0.5
#: The first-view fruit lies nearer than the added one by more than this [m]: a fruit's radius and more.
NEARER_M = 0.03
#: A detected leaf over the first-view fruit's box lies within this of its depth [m]: its depth is the
#: leaf's (a leaf's depth is its box median; a tilted leaf spans a few centimetres).
LEAF_DEPTH_M = 0.03


def _iou(a: Sequence[float], b: Sequence[float]) -> float:
    iw = max(0.0, min(a[2], b[2]) - max(a[0], b[0]))
    ih = max(0.0, min(a[3], b[3]) - max(a[1], b[1]))
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - iw * ih
    return float(iw * ih / union) if union > 0 else 0.0


def _usable(o: Mapping[str, Any]) -> bool:
    box, depth = o.get("bbox"), o.get("depth")
    return (isinstance(box, list) and len(box) == 4 and all(np.isfinite(float(v)) for v in box)
            and depth is not None and np.isfinite(float(depth)) and float(depth) > 0.0)


def seen_twice(objects: Sequence[Mapping[str, Any]], added: Collection[int]) -> list[tuple[int, int]]:
    """(first-view fruit id, added fruit id) for every added fruit that is a first-view fruit seen
    at its occluder's depth (module docstring); each first-view fruit at most once, best overlap first.

    Args:
        objects: the fused scene's objects (boxes in the first image, ``depth`` [m]).
        added: ids of the objects only the second view saw.
    """
    new = {int(i) for i in added}
    usable = [o for o in objects if _usable(o)]
    fruits = [o for o in usable if o.get("class") == "fruit"]
    leaves = [o for o in usable if o.get("class") == "leaf" and int(o["id"]) not in new]
    candidates = []
    for f in fruits:
        if int(f["id"]) not in new:
            continue
        for g in fruits:
            if int(g["id"]) in new:
                continue
            iou = _iou(f["bbox"], g["bbox"])
            z_g = float(g["depth"])
            at_leaf = any(_iou(leaf["bbox"], g["bbox"]) > 0.0 and abs(float(leaf["depth"]) - z_g) <= LEAF_DEPTH_M
                          for leaf in leaves)
            if iou >= SAME_BOX_IOU and float(f["depth"]) - z_g > NEARER_M and at_leaf:
                candidates.append((iou, int(g["id"]), int(f["id"])))
    out: list[tuple[int, int]] = []
    used: set[int] = set()
    for _, g_id, f_id in sorted(candidates, key=lambda c: (-c[0], c[1], c[2])):
        if g_id not in used and f_id not in used:
            used.update((g_id, f_id))
            out.append((g_id, f_id))
    return sorted(out)


__all__ = ["LEAF_DEPTH_M", "NEARER_M", "SAME_BOX_IOU", "seen_twice"]
