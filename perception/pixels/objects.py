"""Detections added from pixel classes: the parts of hidden fruits and leaves the detector missed.

The detector misses most fruits that are more than half hidden, and a leaf behind another leaf in
one box. Their pixels are there: :mod:`perception.pixels.net` labels them, and the aligned depth
image tells which detection they belong to. Both additions keep every detection the model made;
they append new ones (score ``max(tau_det, mean class probability)``), so the learned head's
pairs keep their indices and the relation sources give the added ones their relations from
geometry (:func:`perception.relations.source.apply_source`).

* **Fruits** (:func:`hidden_fruits`): a detected fruit *explains* the fruit pixels of the ellipse
  around its box (1.15 times its half sides plus 3 px) that lie between 0.012 m in front of its
  front surface and its radius plus 0.012 m behind it. The rest are split at depth jumps over
  0.025 m into parts of at least 6 px. A part joins the group, or the detected fruit, whose union
  box still fits one fruit (its longer side at most ``diameter_m`` at that depth: the canopy's
  largest fruit is 0.06 m across) and whose depth is within 0.03 m, largest parts first: a fruit
  cut in two by a stem or a leaf is one fruit. Parts joined to a detected fruit are its own; every
  other group of at least the ground truth's minimum visible area (120 px per megapixel) that
  overlaps no detected fruit at IoU 0.3 is a new fruit, coloured by its pixels.
* **Leaves** (:func:`hidden_leaves`): a detected leaf explains the leaf pixels inside its box from
  its front (the 5th percentile of their depths, less 0.01 m) to 0.04 m behind their median: a
  leaf is a tilted surface. The rest are split at depth jumps over 0.025 m; a part of at least
  800 px at 640x360 (scaled with the image area) whose box overlaps no detected leaf at IoU 0.5 is
  a new leaf. One box over two leaves whose median is the far leaf's explains both.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from perception.boxes import iou_matrix
from perception.graph import Prediction, default_vocab
from perception.pixels.net import CLASSES, FRUIT, LEAF

MIN_VISIBLE_PX_PER_MEGAPIXEL = 120.0  # the ground truth's (agrilogic/sim/ground_truth.py GTConfig)
LEAF_MIN_PX_AT_640x360 = 800
JUMP_M = 0.025  # a depth step this large between neighbouring pixels separates two surfaces


@dataclass(frozen=True)
class Added:
    """What :func:`add_pixel_objects` appended: counts of fruits and leaves."""

    fruits: int
    leaves: int

    def to_json(self) -> dict[str, int]:
        return {"fruits": self.fruits, "leaves": self.leaves}


def box_slice(box: np.ndarray, shape: tuple[int, ...]) -> tuple[slice, slice]:
    c1, r1 = max(0, int(np.floor(box[0]))), max(0, int(np.floor(box[1])))
    c2, r2 = min(shape[1], int(np.ceil(box[2]))), min(shape[0], int(np.ceil(box[3])))
    return slice(r1, max(r1, r2)), slice(c1, max(c1, c2))


def _edges(z: np.ndarray, jump_m: float) -> np.ndarray:
    edge = np.zeros(z.shape, dtype=bool)
    dx, dy = np.abs(np.diff(z, axis=1)) > jump_m, np.abs(np.diff(z, axis=0)) > jump_m
    edge[:, 1:] |= dx
    edge[:, :-1] |= dx
    edge[1:] |= dy
    edge[:-1] |= dy
    return edge


def parts(free: np.ndarray, z: np.ndarray, min_px: int,
          jump_m: float = JUMP_M) -> list[tuple[np.ndarray, tuple[slice, slice], np.ndarray]]:
    """(pixel box, slice, mask in the slice) of every connected part of ``free`` of at least
    ``min_px`` pixels, split where the depth ``z`` jumps by more than ``jump_m``."""
    from scipy import ndimage

    labels, _ = ndimage.label(free & ~_edges(z, jump_m))
    out = []
    for k, sl in enumerate(ndimage.find_objects(labels), 1):
        if sl is None:
            continue
        part = labels[sl] == k
        if int(part.sum()) < min_px:
            continue
        rows, cols = np.nonzero(part)
        box = np.array([sl[1].start + cols.min(), sl[0].start + rows.min(),
                        sl[1].start + cols.max() + 1, sl[0].start + rows.max() + 1], dtype=np.float64)
        out.append((box, sl, part))
    return out


def explained(fruit: np.ndarray, depth_m: np.ndarray, found: np.ndarray, fx_px: float,
              grow: float = 1.15, pad_px: float = 3.0, band_m: float = 0.012) -> np.ndarray:
    """(H, W) the fruit pixels the detected fruit boxes ``found`` explain (module docstring)."""
    h, w = depth_m.shape
    out = np.zeros((h, w), dtype=bool)
    for x1, y1, x2, y2 in np.asarray(found, dtype=np.float64).reshape(-1, 4):
        cx, cy = (x1 + x2) / 2, (y1 + y2) / 2
        rx, ry = (x2 - x1) / 2 * grow + pad_px, (y2 - y1) / 2 * grow + pad_px
        sl = box_slice(np.array([cx - rx, cy - ry, cx + rx + 1, cy + ry + 1]), (h, w))
        yy, xx = np.mgrid[sl]
        ellipse = ((xx - cx) / max(rx, 1.0)) ** 2 + ((yy - cy) / max(ry, 1.0)) ** 2 <= 1.0
        z = depth_m[sl]
        mine = z[ellipse & fruit[sl] & (z > 0)]
        if len(mine) == 0:
            continue
        front = float(np.percentile(mine, 10))
        radius_m = max(x2 - x1, y2 - y1) / 2 * front / fx_px
        out[sl] |= ellipse & fruit[sl] & (z >= front - band_m) & (z <= front + radius_m + band_m)
    return out


@dataclass
class _Group:
    """Fruit pixels taken as one fruit so far: a new one (``detection`` -1) or a detected one's."""

    box: np.ndarray
    depth_m: float
    pixels: int
    prob_sum: float
    colour_sums: np.ndarray
    detection: int


def _longer_side_m(box: np.ndarray, z_m: float, fx_px: float) -> float:
    """The longer side of pixel box ``box`` in metres at depth ``z_m`` (Eq. 24)."""
    return float(max(box[2] - box[0], box[3] - box[1])) * z_m / fx_px


def hidden_fruits(probs: np.ndarray, depth_m: np.ndarray, found: np.ndarray, fx_px: float, min_px: int = 28,
                  part_px: int = 6, same_m: float = 0.03, diameter_m: float = 0.065, new_iou: float = 0.3,
                  grow: bool = False) -> tuple[list[tuple[list[float], float, int]], dict[int, list[float]]]:
    """New fruits (box [px], mean fruit probability, colour index into the fruit classes) from the
    fruit pixels the detected fruits ``found`` do not explain (module docstring); with ``grow``,
    also the detected fruits' boxes widened by the parts they took (by index into ``found``)."""
    z = np.asarray(depth_m, dtype=np.float64)
    p_fruit = probs[list(FRUIT)].sum(axis=0)
    fruit = (p_fruit > 0.5) & (z > 0)
    found = np.asarray(found, dtype=np.float64).reshape(-1, 4)
    free = fruit & ~explained(fruit, z, found, fx_px)
    groups: list[_Group] = []
    for d, b in enumerate(found):
        sl = box_slice(b, z.shape)
        v = z[sl][fruit[sl]]
        if len(v):
            groups.append(_Group(b.copy(), float(np.median(v)), 0, 0.0, np.zeros(len(FRUIT)), d))
    pieces = [(int(part.sum()), box, float(np.median(z[sl][part])), float(p_fruit[sl][part].sum()),
              np.array([probs[c][sl][part].sum() for c in FRUIT])) for box, sl, part in parts(free, z, part_px)]
    for n, box, zp, ps, colour in sorted(pieces, key=lambda t: -t[0]):
        best: tuple[_Group, np.ndarray] | None = None
        best_area = np.inf
        for g in groups:
            u = np.array([min(box[0], g.box[0]), min(box[1], g.box[1]), max(box[2], g.box[2]), max(box[3], g.box[3])])
            if abs(zp - g.depth_m) <= same_m and _longer_side_m(u, min(zp, g.depth_m), fx_px) <= diameter_m:
                area = float((u[2] - u[0]) * (u[3] - u[1]))
                if area < best_area:
                    best, best_area = (g, u), area
        if best is None:
            groups.append(_Group(box, zp, n, ps, colour, -1))
            continue
        g, u = best
        if g.detection < 0:
            g.depth_m = (g.depth_m * g.pixels + zp * n) / (g.pixels + n)
        g.box, g.pixels, g.prob_sum, g.colour_sums = u, g.pixels + n, g.prob_sum + ps, g.colour_sums + colour
    new: list[tuple[list[float], float, int]] = []
    grown: dict[int, list[float]] = {}
    for g in groups:
        if g.detection >= 0:
            if grow and g.pixels > 0:
                grown[g.detection] = [float(v) for v in g.box]
            continue
        if g.pixels < min_px or (len(found) and iou_matrix(g.box, found).max() >= new_iou):
            continue
        new.append(([float(v) for v in g.box], g.prob_sum / g.pixels, int(np.argmax(g.colour_sums))))
    return new, grown


def hidden_leaves(probs: np.ndarray, depth_m: np.ndarray, found: np.ndarray, min_px: int = LEAF_MIN_PX_AT_640x360,
                  band_m: float = 0.04, new_iou: float = 0.5) -> list[tuple[list[float], float]]:
    """New leaves (box [px], mean leaf probability) from the leaf pixels no detected leaf in
    ``found`` explains (module docstring)."""
    z = np.asarray(depth_m, dtype=np.float64)
    leaf = (probs[LEAF] > 0.5) & (z > 0)
    found = np.asarray(found, dtype=np.float64).reshape(-1, 4)
    free = leaf.copy()
    for b in found:
        sl = box_slice(b, z.shape)
        mine = leaf[sl]
        if not mine.any():
            continue
        v = z[sl][mine]
        lo, hi = float(np.percentile(v, 5)) - 0.01, float(np.median(v)) + band_m
        free[sl] &= ~(mine & (z[sl] >= lo) & (z[sl] <= hi))
    out = []
    for box, sl, part in parts(free, z, min_px):
        if len(found) and iou_matrix(box, found).max() >= new_iou:
            continue
        out.append(([float(v) for v in box], float(probs[LEAF][sl][part].mean())))
    return out


def add_pixel_objects(pred: Prediction, probs: np.ndarray, depth_m: np.ndarray, fx_px: float,
                      tau_det: float) -> tuple[Prediction, Added]:
    """``pred`` with the hidden fruits and leaves of ``probs`` appended (module docstring).

    ``probs``: (7, H, W) class probabilities (:func:`perception.pixels.net.class_probs`) of the
    frame whose aligned depth image is ``depth_m``; detections scored below ``tau_det`` count as
    not found."""
    vocab = default_vocab()
    fruit_c, leaf_c = vocab.classes.index("fruit"), vocab.classes.index("leaf")
    h, w = np.shape(depth_m)
    scale = h * w / (640 * 360)
    labels, scores = np.asarray(pred.labels), np.asarray(pred.scores)
    kept = scores >= tau_det
    leaves = hidden_leaves(probs, depth_m, np.asarray(pred.boxes)[kept & (labels == leaf_c)],
                           min_px=max(1, int(round(LEAF_MIN_PX_AT_640x360 * scale))))
    fruits, _ = hidden_fruits(probs, depth_m, np.asarray(pred.boxes)[kept & (labels == fruit_c)], fx_px,
                              min_px=max(4, int(round(MIN_VISIBLE_PX_PER_MEGAPIXEL * h * w / 1e6))))
    if not leaves and not fruits:
        return pred, Added(0, 0)
    n_col = len(vocab.colours)
    colours = np.zeros((len(leaves) + len(fruits), n_col))
    for i, (_, _, c) in enumerate(fruits):
        colours[len(leaves) + i, vocab.colours.index(CLASSES[FRUIT[c]])] = 1.0
    old_colours = pred.colour_scores if pred.colour_scores is not None else np.zeros((len(labels), n_col))
    out = replace(
        pred,
        boxes=np.concatenate([np.asarray(pred.boxes).reshape(-1, 4),
                              np.array([b for b, _ in leaves] + [b for b, _, _ in fruits]).reshape(-1, 4)]),
        labels=np.concatenate([labels, np.full(len(leaves), leaf_c), np.full(len(fruits), fruit_c)]),
        scores=np.concatenate([scores, [max(tau_det, q) for _, q in leaves], [max(tau_det, q) for _, q, _ in fruits]]),
        colour_scores=np.concatenate([np.asarray(old_colours).reshape(len(labels), n_col), colours]))
    return out, Added(len(fruits), len(leaves))
