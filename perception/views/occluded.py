"""What hides a fruit that only the second view saw, seen from the first camera.

A fruit the first view's detector missed and the second view found is added to the fused scene
with its box carried into the first image (:func:`perception.views.fuse.fuse_views`). The second
view's own relations on it describe the second camera. But the plan is made, screened and
executed from the first pose: whether the secondary arm must push a leaf before the primary arm
approaches the fruit (Eq. 31) depends on what hides it *there*. :func:`first_view_occluded` asks
the geometric relation source (:mod:`perception.relations.geometric`: the boxes and the first
view's own depth image) for ``<f occluded j>`` on each added fruit ``f``, with every object of the
fused scene as a possible occluder. A leaf that fills the carried box lies in front of the fruit's
depth there, so the fruit gets its ``occluded`` relation, as a fruit the first view did detect would.

numpy only (no torch); the inputs are not changed.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from typing import TypedDict

import numpy as np

from perception.relations.depth import DepthView
from perception.relations.geometric import holds, relation_evidence
from perception.views.fuse import RelationJson

#: The score such a relation carries: the geometric source's (1 where the relation holds).
GEOMETRIC_SCORE = 1.0


class BoxedObjectJson(TypedDict):
    """The keys :func:`first_view_occluded` reads of a fused scene's object (it has others)."""

    id: int
    bbox: list[float]


def first_view_occluded(objects: Sequence[BoxedObjectJson], classes: Sequence[str], view: DepthView,
                        subjects: Collection[int]) -> list[RelationJson]:
    """``<f occluded j>`` for every ``f`` in ``subjects`` that the first view's depth shows hidden by ``j``.

    Args:
        objects: the fused scene's objects (boxes in the first image), every one a possible occluder.
        classes: their class tokens, in the same order.
        view: the first view's depth image and intrinsics.
        subjects: ids of the objects to ask about (the fruits the second view added).
    """
    if not objects or not subjects:
        return []
    boxes = np.array([[float(v) for v in o["bbox"]] for o in objects], dtype=np.float64)
    held = holds(relation_evidence(boxes, classes, view), ("occluded",))[:, :, 0]
    ids = [int(o["id"]) for o in objects]
    wanted = {int(s) for s in subjects}
    return [{"subject": ids[i], "predicate": "occluded", "object": ids[j], "score": GEOMETRIC_SCORE}
            for i, j in zip(*np.nonzero(held), strict=True) if ids[i] in wanted]


__all__ = ["GEOMETRIC_SCORE", "BoxedObjectJson", "first_view_occluded"]
