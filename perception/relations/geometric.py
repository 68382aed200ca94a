"""Relations from geometry: predicted boxes + the aligned depth image + the intrinsics.

The simulator's ground truth derives ``occluded``, ``in_front_of`` and ``near`` from the 3-D
scene (full masks, the z-buffer, the organs' surfaces) and ``attached_to`` from the plant tree
(``agrilogic/sim/ground_truth.py``). A robot has none of these; this source estimates the same
relations from what it does have, with the ground truth's thresholds where one exists
(:class:`GeometricConfig`):

* **Depth** of a detection: :func:`perception.relations.depth.object_depth_m`, except for a fruit
  whose box median another detection's depth explains (a leaf filling a mostly hidden fruit's
  visible box): its depth is then looked for behind that detection
  (:func:`perception.relations.depth.fruit_depths_m`; ``fruit_behind``, on by default).
* **Amodal region** of a detection: its box, except for a fruit, which is a sphere and so a
  disc: the square of side max(box side, the smallest fruit's diameter at that depth) that holds
  the visible box, shifted along each axis toward where the pixels just outside the box are in
  front of the fruit (the occluder cut it there).
* **Occluded pixels** of i: pixels of i's amodal region nearer than i by ``front_margin_m``
  (plus a third of a fruit's radius: a sphere's own surface spans its radius in depth). Each is
  given to the detection whose box holds it and whose depth is closest to the pixel's, among
  those in front of i. ``count[i, j]`` is how many went to j.
* ``<i occluded j>``: ``count[i, j]`` is at least ``occluded_min_share`` of i's amodal area
  (the ground truth's ``occluded_min_fraction`` of the full mask).
* ``<i in_front_of j>``: ``count[j, i] >= in_front_min_px`` and ``count[j, i] > count[i, j]``
  (the ground truth: i seen over j more often than the reverse, on at least 4 mask pixels).
* ``<i near j>``, both ways: the 3-D surface distance is at most ``near_max_m``. A fruit is a
  sphere (centre back-projected from its amodal disc, radius from its side at its depth); any
  other detection is the point cloud of its own pixels (depth within ``own_band_m`` of its own).
* ``<i attached_to j>``: j is the nearest detection of i's parent class (fruit -> pedicel,
  pedicel -> stem, leaf -> stem), within ``attach_max_m``: the plant's organs touch their parent.

:func:`relation_evidence` measures all of it (:class:`Evidence`); :func:`geometric_scores` turns
it into the per-pair predicate scores of a :class:`perception.graph.Prediction` (1 where the
relation holds, as the ground truth scores them; several on one pair: the first in ontology
order wins, as the gate's tie-break does on the ground truth, Eq. 20).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from perception.relations.depth import BEHIND_MAX_M, OWN_BAND_M, DepthView, crop, fruit_depths_m, object_depth_m

PARENT_CLASS = {"fruit": "pedicel", "pedicel": "stem", "leaf": "stem"}
FAR_M = 0.2  # surface distances beyond this are kept as a lower bound only (every threshold is below it)


@dataclass(frozen=True)
class GeometricConfig:
    """Thresholds (ground truth's where it has one: agrilogic/sim/ground_truth.py GTConfig)."""

    occluded_min_share: float = 0.10  # GTConfig.occluded_min_fraction
    in_front_min_px_at_320: int = 4  # GTConfig.in_front_min_px, on masks about 320 px wide
    near_max_m: float = 0.04  # GTConfig.near_max_m
    attach_max_m: float = 0.03  # an organ's surface within this of its parent's
    front_margin_m: float = 0.015  # a pixel this much nearer than an object is not that object
    own_band_m: float = OWN_BAND_M  # an object's own pixels: depth within this of its depth
    fruit_min_radius_m: float = 0.018  # the smallest fruit the canopy grows (plants.py fruit_radius_m)
    max_points: int = 120  # point-cloud subsample per detection (deterministic)
    behind_max_m: float = BEHIND_MAX_M  # a fruit's depth behind the occluder that fills its box, at most this
    fruit_behind: bool = True  # a fruit's box median that another detection explains: look behind it

    def in_front_min_px(self, width: int) -> int:
        scale = max(1, width // 320)
        return self.in_front_min_px_at_320 * scale * scale


DEFAULT_CONFIG = GeometricConfig()


@dataclass(frozen=True)
class Evidence:
    """Geometric evidence over N detections (arrays read-only; rows of inactive ones are 0 / inf).

    Attributes:
        count: (N, N) occluded pixels of i's amodal region given to j [px].
        area: (N,) i's amodal area [px].
        distance_m: (N, N) 3-D surface distance [m] (inf when unknown).
        parent: (N,) index of i's nearest parent-class detection within ``attach_max_m``, -1 if none.
        active: (N,) which detections took part (score >= tau_det, valid depth).
        in_front_min_px: the ``in_front_of`` pixel threshold at this image width.
    """

    count: np.ndarray
    area: np.ndarray
    distance_m: np.ndarray
    parent: np.ndarray
    active: np.ndarray
    in_front_min_px: int

    @property
    def share(self) -> np.ndarray:
        """(N, N) ``count[i, j] / area[i]``: the share of i's amodal region that shows j."""
        return np.asarray(self.count / np.maximum(self.area, 1.0)[:, None])


def _amodal(box: np.ndarray, cls: str, z: float, view: DepthView, cfg: GeometricConfig) -> np.ndarray:
    """The amodal box (x1, y1, x2, y2) of a detection (module docstring)."""
    if cls != "fruit":
        return box.astype(np.float64)
    w, h = box[2] - box[0], box[3] - box[1]
    side = max(w, h, 2.0 * cfg.fruit_min_radius_m * view.fx / max(z, 1e-3))
    out = box.astype(np.float64).copy()
    d = view.depth_m
    margin = cfg.front_margin_m
    for lo, hi, extent, vertical in ((0, 2, w, False), (1, 3, h, True)):
        extra = side - extent
        if extra <= 0.5:
            continue
        if vertical:
            before = np.array([box[0], box[1] - extra, box[2], box[1]])
            after = np.array([box[0], box[3], box[2], box[3] + extra])
        else:
            before = np.array([box[0] - extra, box[1], box[0], box[3]])
            after = np.array([box[2], box[1], box[2] + extra, box[3]])
        n_before, n_after = (int(((p > 0) & (p < z - margin)).sum()) for p in (crop(d, before)[0], crop(d, after)[0]))
        frac = n_before / (n_before + n_after) if n_before + n_after else 0.5
        out[lo] = box[lo] - extra * frac
        out[hi] = out[lo] + side
    return out


def _radius_m(amodal: np.ndarray, z: float, view: DepthView) -> float:
    return float(0.25 * ((amodal[2] - amodal[0]) / view.fx + (amodal[3] - amodal[1]) / view.fy) * z)


def relation_evidence(boxes: np.ndarray, classes: Sequence[str], view: DepthView,
                      active: Sequence[bool] | np.ndarray | None = None,
                      config: GeometricConfig = DEFAULT_CONFIG) -> Evidence:
    """Measure the geometric evidence of every ordered pair of detections (module docstring).

    Args:
        boxes: (N, 4) predicted boxes [px], in the depth image's frame.
        classes: the N class tokens.
        view: the aligned depth image and intrinsics.
        active: which detections to use (default all); the others get no evidence.
    """
    boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    n = len(boxes)
    d = view.depth_m
    h, w = view.shape
    act = np.ones(n, bool) if active is None else np.asarray(active, bool).copy()
    z = np.array([object_depth_m(d, boxes[i], classes[i]) if act[i] else np.nan for i in range(n)])
    act &= np.isfinite(z)
    if config.fruit_behind:  # a fruit's box filled by an occluder (depth_behind_m); inactive ones are NaN
        z = np.asarray(fruit_depths_m(d, boxes, classes, z, config.own_band_m, config.behind_max_m), dtype=np.float64)
    amodal = np.array([_amodal(boxes[i], classes[i], float(z[i]), view, config) if act[i] else boxes[i]
                       for i in range(n)]).reshape(-1, 4)
    radius = np.array([_radius_m(amodal[i], float(z[i]), view) if act[i] and classes[i] == "fruit" else 0.0
                       for i in range(n)])
    count = np.zeros((n, n))
    area = np.zeros(n)
    clouds: list[np.ndarray] = []
    for i in range(n):
        clouds.append(np.zeros((0, 3)))
        if not act[i]:
            continue
        margin = config.front_margin_m + radius[i] / 3.0
        reg = amodal[i]
        r0, r1 = max(int(np.floor(reg[1])), 0), min(int(np.ceil(reg[3])), h)
        c0, c1 = max(int(np.floor(reg[0])), 0), min(int(np.ceil(reg[2])), w)
        if r1 <= r0 or c1 <= c0:
            continue
        vv, uu = np.mgrid[r0:r1, c0:c1]
        dd = d[r0:r1, c0:c1]
        inside = np.ones(dd.shape, bool)
        if classes[i] == "fruit":  # the disc inscribed in the amodal square
            ccx, ccy, rad = 0.5 * (reg[0] + reg[2]), 0.5 * (reg[1] + reg[3]), 0.5 * (reg[2] - reg[0])
            inside = (uu + 0.5 - ccx) ** 2 + (vv + 0.5 - ccy) ** 2 <= rad * rad
        front = inside & (dd > 0) & (dd < z[i] - margin)
        own = inside & (dd > 0) & ~front & (dd <= z[i] + config.own_band_m + radius[i])
        area[i] = np.pi * rad * rad if classes[i] == "fruit" else float(own.sum() + front.sum())
        _cloud_from(i, own, uu, vv, dd, boxes[i], view, config, clouds)
        fv, fu, fd = vv[front], uu[front], dd[front]
        if fd.size == 0:
            continue
        best = np.full(fd.shape, np.inf)
        owner = np.full(fd.shape, -1)
        for j in range(n):
            if j == i or not act[j] or z[j] >= z[i] - 0.5 * margin:
                continue
            b = boxes[j]
            inj = (fu + 0.5 >= b[0]) & (fu + 0.5 <= b[2]) & (fv + 0.5 >= b[1]) & (fv + 0.5 <= b[3])
            cost = np.where(inj, np.abs(fd - z[j]), np.inf)
            better = cost < best
            best[better], owner[better] = cost[better], j
        got = owner[owner >= 0]
        if got.size:
            idx, cnt = np.unique(got, return_counts=True)
            count[i, idx] = cnt
    dist = _distances(n, act, classes, amodal, z, radius, clouds, view)
    parent = np.full(n, -1)
    for i in range(n):
        want = PARENT_CLASS.get(classes[i])
        if not act[i] or want is None:
            continue
        cand = [j for j in range(n) if j != i and act[j] and classes[j] == want and dist[i, j] <= config.attach_max_m]
        if cand:
            parent[i] = min(cand, key=lambda j: (dist[i, j], j))
    arrays = [count, area, dist, parent, act]
    for a in arrays:
        a.setflags(write=False)
    return Evidence(count, area, dist, parent, act, config.in_front_min_px(w))


def _cloud_from(i: int, own: np.ndarray, uu: np.ndarray, vv: np.ndarray, dd: np.ndarray, box: np.ndarray,
                view: DepthView, cfg: GeometricConfig, clouds: list[np.ndarray]) -> None:
    """Detection i's own pixels inside its visible box, back-projected (Eq. 24), subsampled."""
    inbox = own & (uu + 0.5 >= box[0]) & (uu + 0.5 <= box[2]) & (vv + 0.5 >= box[1]) & (vv + 0.5 <= box[3])
    u, v, z = uu[inbox] + 0.5, vv[inbox] + 0.5, dd[inbox]
    if z.size > cfg.max_points:
        pick = np.linspace(0, z.size - 1, cfg.max_points).astype(int)
        u, v, z = u[pick], v[pick], z[pick]
    clouds[i] = np.stack([(u - view.cx) / view.fx * z, (v - view.cy) / view.fy * z, z], axis=1)


def _distances(n: int, act: np.ndarray, classes: Sequence[str], amodal: np.ndarray, z: np.ndarray,
               radius: np.ndarray, clouds: list[np.ndarray], view: DepthView) -> np.ndarray:
    """(N, N) surface distances [m]: fruits as spheres, everything else as its point cloud."""
    centre = np.zeros((n, 3))
    for i in range(n):
        if act[i] and classes[i] == "fruit":
            u, v = 0.5 * (amodal[i, 0] + amodal[i, 2]), 0.5 * (amodal[i, 1] + amodal[i, 3])
            zc = z[i] + 0.6 * radius[i]  # the visible surface's median lies about 0.4 r in front of the centre
            centre[i] = [(u - view.cx) / view.fx * zc, (v - view.cy) / view.fy * zc, zc]
    lo, hi = np.full((n, 3), np.inf), np.full((n, 3), -np.inf)  # 3-D bounds of each detection
    for i in range(n):
        if act[i] and classes[i] == "fruit":
            lo[i], hi[i] = centre[i] - radius[i], centre[i] + radius[i]
        elif act[i] and len(clouds[i]):
            lo[i], hi[i] = clouds[i].min(axis=0), clouds[i].max(axis=0)
    dist = np.full((n, n), np.inf)
    for i in range(n):
        if not act[i]:
            continue
        for j in range(i + 1, n):
            if not act[j]:
                continue
            gap = float(np.linalg.norm(np.maximum(0.0, np.maximum(lo[i] - hi[j], lo[j] - hi[i]))))
            if gap > FAR_M:  # a lower bound already beyond any threshold: no need for the exact distance
                dist[i, j] = dist[j, i] = gap
                continue
            fi, fj = classes[i] == "fruit", classes[j] == "fruit"
            if fi and fj:
                s = float(np.linalg.norm(centre[i] - centre[j]) - radius[i] - radius[j])
            elif fi or fj:
                f, o = (i, j) if fi else (j, i)
                if not len(clouds[o]):
                    continue
                s = float(np.min(np.linalg.norm(clouds[o] - centre[f], axis=1)) - radius[f])
            else:
                if not (len(clouds[i]) and len(clouds[j])):
                    continue
                s = float(np.min(np.linalg.norm(clouds[i][:, None, :] - clouds[j][None, :, :], axis=2)))
            dist[i, j] = dist[j, i] = max(0.0, s)
    return dist


def holds(evidence: Evidence, predicates: Sequence[str], config: GeometricConfig = DEFAULT_CONFIG) -> np.ndarray:
    """(N, N, |R|) booleans: which predicate holds on which ordered pair (module docstring)."""
    n = len(evidence.area)
    out = np.zeros((n, n, len(predicates)), bool)
    cnt = evidence.count
    both = evidence.active[:, None] & evidence.active[None, :] & ~np.eye(n, dtype=bool)
    rules = {
        "occluded": evidence.share >= config.occluded_min_share,
        "in_front_of": (evidence.in_front_min_px <= cnt.T) & (cnt < cnt.T),
        "near": evidence.distance_m <= config.near_max_m,
        "attached_to": np.zeros((n, n), bool),
    }
    for i in np.flatnonzero(evidence.parent >= 0):
        rules["attached_to"][i, evidence.parent[i]] = True
    for k, p in enumerate(predicates):
        if p in rules:
            out[:, :, k] = rules[p] & both
    return out


def first_held(held: np.ndarray) -> np.ndarray:
    """Per pair, only the first held predicate (ontology order) kept: the gate's tie-break (Eq. 20)."""
    out = np.zeros_like(held)
    any_held = held.any(axis=-1)
    first = np.argmax(held, axis=-1)
    ii, jj = np.nonzero(any_held)
    out[ii, jj, first[ii, jj]] = True
    return out


def geometric_scores(evidence: Evidence, pairs: np.ndarray, predicates: Sequence[str],
                     config: GeometricConfig = DEFAULT_CONFIG) -> np.ndarray:
    """(P, |R|) scores for the ordered ``pairs``: 1 on the one predicate kept per pair, else 0."""
    held = first_held(holds(evidence, predicates, config))
    pairs = np.asarray(pairs, dtype=np.int64).reshape(-1, 2)
    return held[pairs[:, 0], pairs[:, 1]].astype(np.float64)
