"""Box arithmetic on [x1, y1, x2, y2] pixel boxes (numpy only)."""

from __future__ import annotations

import numpy as np


def iou_matrix(a: np.ndarray, b: np.ndarray, plus_one: bool = False) -> np.ndarray:
    """Pairwise intersection over union, shape (len(a), len(b)).

    Args:
        a, b: (N, 4) and (M, 4) boxes [x1, y1, x2, y2] in pixels.
        plus_one: use the legacy inclusive-pixel convention (width = x2 - x1 + 1) of
            maskrcnn-benchmark, which SGG-Benchmark's evaluator inherits. The default is the
            continuous convention of COCO and torchvision.
    """
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    off = 1.0 if plus_one else 0.0
    area_a = (a[:, 2] - a[:, 0] + off) * (a[:, 3] - a[:, 1] + off)
    area_b = (b[:, 2] - b[:, 0] + off) * (b[:, 3] - b[:, 1] + off)
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    wh = np.clip(rb - lt + off, 0.0, None)
    inter = wh[..., 0] * wh[..., 1]
    union = area_a[:, None] + area_b[None, :] - inter
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(union > 0, inter / union, 0.0)
    return out


def crowd_overlap(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise intersection over the area of ``a``, shape (len(a), len(b)): COCO's IoU of a
    detection ``a`` with a crowd region ``b`` (pycocotools' ``iscrowd`` convention)."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    area_a = (a[:, 2] - a[:, 0]) * (a[:, 3] - a[:, 1])
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    wh = np.clip(rb - lt, 0.0, None)
    inter = wh[..., 0] * wh[..., 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(area_a[:, None] > 0, inter / area_a[:, None], 0.0)
    return out


def union_box(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest boxes holding both a[k] and b[k] (b_{i u j} of Eq. 13)."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 4)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 4)
    return np.concatenate([np.minimum(a[:, :2], b[:, :2]), np.maximum(a[:, 2:], b[:, 2:])], axis=1)


def clip_boxes(boxes: np.ndarray, width: float, height: float, min_size: float = 1.0) -> np.ndarray:
    """Clip boxes to the image and keep each at least ``min_size`` pixels wide and high."""
    out = np.asarray(boxes, dtype=np.float64).reshape(-1, 4).copy()
    out[:, [0, 2]] = np.clip(out[:, [0, 2]], 0.0, width)
    out[:, [1, 3]] = np.clip(out[:, [1, 3]], 0.0, height)
    for lo, hi, limit in ((0, 2, width), (1, 3, height)):
        short = out[:, hi] - out[:, lo] < min_size
        out[short, hi] = np.minimum(out[short, lo] + min_size, limit)
        out[short, lo] = out[short, hi] - min_size
    return out
