"""What the first camera sees of a fruit that only the second view found: its visible box.

A fruit the first view's detector missed and the second view found is added to the fused scene
with its box carried into the first image (:func:`perception.views.fuse.moved_object`). That box
holds what the *second* camera saw, usually more of the fruit than the first camera sees. The rules
rank thinning targets by box area, the *visible* box of the rule sheet (Section 4.2,
asp/reference.lp `sheet_area`). The first view's detector would have given a fruit it found that
visible box. So the carried box is cut down to the part the first view's depth image shows at the
fruit's depth: the pixels no nearer than :data:`FRONT_BAND_M` in front of the fruit's carried depth
(nearer ones belong to its occluder) and no farther than :data:`BACK_BAND_M` behind it (farther ones
belong to the background; a tomato's radius is under 0.03 m, so its rim lies within that band).
The box of those pixels replaces the carried one. A fruit with fewer than :data:`MIN_VISIBLE_PX`
such pixels keeps its carried box: the first view shows nothing of it to measure.

Call it after :func:`perception.views.occluded.first_view_occluded`, which needs the whole carried
box to see the leaf in front of the fruit. numpy only; the inputs are not changed.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from perception.relations.depth import DepthView

#: A pixel this much nearer than the fruit's depth [m] shows its occluder, not the fruit.
FRONT_BAND_M = 0.02
#: A pixel this much farther than the fruit's depth [m] shows what lies behind it.
BACK_BAND_M = 0.04
#: The fewest first-view pixels [px] that make a visible box.
MIN_VISIBLE_PX = 4


def first_view_box(box_px: Sequence[float], depth_m: float, view: DepthView) -> list[float] | None:
    """The part of ``box_px`` (x1, y1, x2, y2 in the first image) whose first-view depth lies within
    [``depth_m`` - FRONT_BAND_M, ``depth_m`` + BACK_BAND_M], as a box; None when fewer than
    MIN_VISIBLE_PX pixels do (or the box or depth is unusable)."""
    if len(box_px) != 4 or not np.isfinite(depth_m) or depth_m <= 0.0:
        return None
    h, w = view.shape
    x1, y1, x2, y2 = (float(v) for v in box_px)
    if not all(np.isfinite(v) for v in (x1, y1, x2, y2)):
        return None
    c1, r1 = max(0, int(np.floor(x1))), max(0, int(np.floor(y1)))
    c2, r2 = min(w, int(np.ceil(x2))), min(h, int(np.ceil(y2)))
    if c2 <= c1 or r2 <= r1:
        return None
    patch = view.depth_m[r1:r2, c1:c2]
    seen = (patch > 0.0) & (patch >= depth_m - FRONT_BAND_M) & (patch <= depth_m + BACK_BAND_M)
    if int(seen.sum()) < MIN_VISIBLE_PX:
        return None
    rows, cols = np.nonzero(seen)
    return [float(c1 + cols.min()), float(r1 + rows.min()), float(c1 + cols.max() + 1), float(r1 + rows.max() + 1)]


__all__ = ["BACK_BAND_M", "FRONT_BAND_M", "MIN_VISIBLE_PX", "first_view_box"]
