"""Hand-made box-and-depth scenes for the relation-source tests (numpy only)."""

from __future__ import annotations

import numpy as np

from perception.relations.depth import DepthView

W, H, F = 120, 100, 300.0  # image [px], focal length [px]
BACKGROUND_M = 1.0


def disc(depth: np.ndarray, cx: float, cy: float, r: float, z: float) -> None:
    """Paint a fruit (a disc at depth z [m]) where it is nearer than what is there."""
    vv, uu = np.mgrid[0:H, 0:W]
    m = ((uu + 0.5 - cx) ** 2 + (vv + 0.5 - cy) ** 2 <= r * r) & ((depth == 0) | (depth > z))
    depth[m] = z


def rect(depth: np.ndarray, x1: int, y1: int, x2: int, y2: int, z: float) -> None:
    """Paint a flat leaf (a rectangle at depth z [m]) where it is nearer than what is there."""
    patch = depth[y1:y2, x1:x2]
    patch[(patch == 0) | (patch > z)] = z


def visible_box(depth: np.ndarray, z: float) -> list[float]:
    """The box of the pixels at exactly depth z (what a detector would box)."""
    vs, us = np.nonzero(np.isclose(depth, z))
    return [float(us.min()), float(vs.min()), float(us.max() + 1), float(vs.max() + 1)]


def leaf_and_fruit(leaf_in_front: bool) -> tuple[DepthView, np.ndarray, list[str]]:
    """A fruit (r = 15 px at 0.5 m, 2.5 cm) and a leaf over its lower half, 0.1 m in front of
    it or 0.1 m behind it. Returns the view, the visible boxes [fruit, leaf] and the classes."""
    depth = np.full((H, W), BACKGROUND_M)
    z_fruit, z_leaf = 0.5, 0.4 if leaf_in_front else 0.6
    for paint in (lambda: disc(depth, 60, 50, 15, z_fruit), lambda: rect(depth, 40, 52, 80, 80, z_leaf)):
        paint()
    boxes = np.array([visible_box(depth, z_fruit), visible_box(depth, z_leaf)])
    return DepthView(depth, F, F, W / 2, H / 2), boxes, ["fruit", "leaf"]
