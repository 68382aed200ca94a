"""Hand-made class probabilities and depth for the pixel-object tests (numpy only)."""

from __future__ import annotations

import numpy as np

from perception.pixels.net import CLASSES

FX = 462.87
H, W = 120, 200


def disc(cx: float, cy: float, r: float) -> np.ndarray:
    yy, xx = np.mgrid[0:H, 0:W]
    return np.asarray((xx - cx) ** 2 + (yy - cy) ** 2 <= r * r)


def one_hot(cls: np.ndarray) -> np.ndarray:
    probs = np.zeros((len(CLASSES), H, W))
    probs[cls, np.arange(H)[:, None], np.arange(W)[None, :]] = 1.0
    return probs


def fruit_behind_leaf(hidden_depth_m: float = 0.52, stem: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Class probabilities and depth: a green fruit in plain view at 0.50 m (disc at x 50), a second
    green fruit (disc at x 140) at ``hidden_depth_m`` of which a leaf at 0.45 m hides the left half,
    on an empty background; with ``stem``, a stem at 0.40 m cuts the hidden fruit's visible half in two."""
    depth = np.zeros((H, W))
    cls = np.zeros((H, W), dtype=int)
    seen = disc(50, 60, 18)
    depth[seen], cls[seen] = 0.50, CLASSES.index("green")
    other = disc(140, 60, 18)
    depth[other], cls[other] = hidden_depth_m, CLASSES.index("green")
    depth[20:100, 110:142], cls[20:100, 110:142] = 0.45, CLASSES.index("leaf")
    if stem:
        depth[:, 149:152], cls[:, 149:152] = 0.40, CLASSES.index("stem")
    return one_hot(cls), depth


def leaf_behind_leaf(back_m: float = 0.55) -> tuple[np.ndarray, np.ndarray]:
    """A leaf at 0.45 m (x 20-120, y 10-60) over a second one at ``back_m`` (x 60-180, y 40-110)."""
    depth = np.full((H, W), 1.5)
    cls = np.zeros((H, W), dtype=int)
    for (x1, y1, x2, y2), z in (((20, 10, 120, 60), 0.45), ((60, 40, 180, 110), back_m)):
        patch, labels = depth[y1:y2, x1:x2], cls[y1:y2, x1:x2]
        keep = patch > z
        patch[keep], labels[keep] = z, CLASSES.index("leaf")
    return one_hot(cls), depth
