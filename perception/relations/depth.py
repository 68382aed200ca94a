"""The aligned depth image and the camera intrinsics, as a relation source reads them.

A relation source that uses geometry sees what a robot sees: the predicted boxes, the depth
image aligned with the RGB frame (metres along the optical axis, 0 = no return) and the pinhole
intrinsics. :class:`DepthView` checks and holds the two; :func:`load_depth` reads a ``.npy``
(float metres) or a 16-bit ``.png`` (millimetres), :func:`load_camera` the ``camera`` block of
a scene JSON (or a bare ``{"fx", "fy", "cx", "cy"}`` object).

Per-object depth (:func:`object_depth_m`) follows the reasoning of ``motion/depth.py`` (which
perception may not import: it sits below motion): a fruit or a stem fills its box, so the box
median is its depth; a leaf or a pedicel fills little of its box, so its depth is its box's front
surface (the median of the depths within ``FRONT_BAND_M`` of the box's 5th percentile).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agrilogic.errors import InputError

FRONT_SURFACE_CLASSES = frozenset({"leaf", "pedicel"})
FRONT_BAND_M = 0.10
FRONT_PERCENTILE = 5.0
#: Share of a fruit's box that must be left, behind its occluder, for :func:`depth_behind_m` to move it.
CORNERS_SHARE = 0.25
#: An object's own pixels: depth within this of its depth [m] (the geometric source's ``own_band_m``).
OWN_BAND_M = 0.04
#: How far behind the occluder that fills its box a fruit may be [m] (a plant row; farther is background).
BEHIND_MAX_M = 0.15


@dataclass(frozen=True)
class DepthView:
    """A depth image [m] (H, W; read-only; 0 or non-finite = no return) and its intrinsics [px]."""

    depth_m: np.ndarray
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        d = np.asarray(self.depth_m, dtype=np.float64)
        if d.ndim != 2 or d.size == 0:
            raise InputError("depth image", f"expected a non-empty 2-D array, got shape {d.shape}")
        d = np.where(np.isfinite(d) & (d > 0.0), d, 0.0)
        d.setflags(write=False)
        object.__setattr__(self, "depth_m", d)
        for name in ("fx", "fy", "cx", "cy"):
            v = float(getattr(self, name))
            if not np.isfinite(v) or (name in ("fx", "fy") and v <= 0.0):
                raise InputError("camera", f"{name} must be a finite number{' > 0' if name in ('fx', 'fy') else ''}"
                                           f", got {getattr(self, name)!r}")
            object.__setattr__(self, name, v)

    @property
    def shape(self) -> tuple[int, int]:
        h, w = self.depth_m.shape
        return int(h), int(w)

    @staticmethod
    def from_camera(depth_m: np.ndarray, camera: Mapping[str, Any]) -> DepthView:
        """From a scene's ``camera`` block (``fx``, ``fy``, ``cx``, ``cy``; other keys ignored)."""
        try:
            return DepthView(depth_m, *(float(camera[k]) for k in ("fx", "fy", "cx", "cy")))
        except KeyError as exc:
            raise InputError("camera", f"missing {exc.args[0]!r} (need fx, fy, cx, cy)") from None
        except (TypeError, ValueError):
            raise InputError("camera", "fx, fy, cx and cy must be numbers") from None


def crop(depth_m: np.ndarray, box: np.ndarray) -> tuple[np.ndarray, int, int]:
    """The depth patch inside ``box`` (x1, y1, x2, y2 px) and its top-left (row, column)."""
    h, w = depth_m.shape
    c0, c1 = max(int(np.floor(box[0])), 0), min(int(np.ceil(box[2])), w)
    r0, r1 = max(int(np.floor(box[1])), 0), min(int(np.ceil(box[3])), h)
    if c1 <= c0 or r1 <= r0:
        return np.zeros((0, 0)), r0, c0
    return depth_m[r0:r1, c0:c1], r0, c0


def object_depth_m(depth_m: np.ndarray, box: np.ndarray, cls: str) -> float:
    """An object's depth [m] from its box: box median, or the front surface for leaves and
    pedicels (module docstring); NaN when the box holds no valid depth."""
    patch, _, _ = crop(depth_m, box)
    vals = patch[patch > 0.0]
    if vals.size == 0:
        return float("nan")
    if cls in FRONT_SURFACE_CLASSES:
        front = float(np.percentile(vals, FRONT_PERCENTILE))
        vals = vals[vals <= front + FRONT_BAND_M]
    return float(np.median(vals))


def depth_behind_m(depth_m: np.ndarray, box: np.ndarray, z_m: float, others: list[tuple[np.ndarray, float]],
                   band_m: float, behind_max_m: float, min_px: int = 8) -> float:
    """A fruit's depth [m] when its box median ``z_m`` is an occluder's: the front surface of the box's
    pixels that no other detection explains, if it lies behind ``z_m``; else ``z_m``.

    A fruit half hidden by a leaf has a visible box that the leaf fills: the median of the box is
    the leaf's depth, and nothing would then be in front of the fruit. ``others`` are the other
    detections' (box, depth) pairs; those within ``band_m`` of ``z_m`` may fill the box (a leaf well
    behind the fruit must not take the fruit's own pixels), and a pixel inside one of their boxes,
    within ``band_m`` of its depth, is theirs. Of the pixels left, the front surface (the median of
    those within two fruit radii, ``band_m``, of their 5th percentile) is the fruit's depth when it is
    more than ``band_m`` / 4 behind ``z_m``, at most ``behind_max_m`` behind (the occluder and the
    fruit share a plant row; farther is the background), and holds at least :data:`CORNERS_SHARE` of
    the box: a fruit in plain view whose pixels a leaf just behind it took leaves only the box's
    corners (1 - pi/4, 21 %). Unchanged otherwise, and when fewer than ``min_px`` pixels are left
    (:func:`fruit_depths_m` calls it for every fruit of a scene).
    """
    patch, r0, c0 = crop(depth_m, box)
    others = [(b, z) for b, z in others if abs(z - z_m) <= band_m]  # those that may fill the box
    if patch.size == 0 or not others:
        return z_m
    vv, uu = np.mgrid[r0:r0 + patch.shape[0], c0:c0 + patch.shape[1]]
    left = np.isfinite(patch) & (patch > 0.0)
    for b, z in others:
        inside = (uu + 0.5 >= b[0]) & (uu + 0.5 <= b[2]) & (vv + 0.5 >= b[1]) & (vv + 0.5 <= b[3])
        left &= ~(inside & (np.abs(patch - z) <= band_m))
    vals = patch[left]
    if vals.size < min_px:
        return z_m
    front = float(np.percentile(vals, FRONT_PERCENTILE))
    behind = vals[vals <= front + band_m]
    z_behind = float(np.median(behind))
    if not z_m + band_m / 4.0 < z_behind <= z_m + behind_max_m:
        return z_m
    return z_behind if behind.size >= CORNERS_SHARE * patch.size else z_m


def fruit_depths_m(depth_m: np.ndarray, boxes: Sequence[Sequence[float]] | np.ndarray, classes: Sequence[str],
                   depths_m: Sequence[float] | np.ndarray, band_m: float = OWN_BAND_M,
                   behind_max_m: float = BEHIND_MAX_M) -> list[float]:
    """``depths_m`` (one per object, NaN where none) with every fruit's put through
    :func:`depth_behind_m` against all the other objects: the one rule the geometric source and the
    motion layer's placement (``motion/depth.py:scene_depths``) share."""
    others = [(np.asarray(b, dtype=np.float64), float(z)) for b, z in zip(boxes, depths_m, strict=True)]
    out = [float(z) for z in depths_m]
    for i, cls in enumerate(classes):
        if cls == "fruit" and np.isfinite(out[i]):
            out[i] = depth_behind_m(depth_m, others[i][0], out[i], others[:i] + others[i + 1:], band_m, behind_max_m)
    return out


def load_depth(path: str | Path) -> np.ndarray:
    """A depth image file as metres: ``.npy`` (float metres) or 16-bit ``.png`` (millimetres).

    Raises:
        InputError: missing, unreadable, or not a 2-D single-channel image.
    """
    p = Path(path)
    where = f"--depth {p}"
    if not p.is_file():
        raise InputError(where, "file not found")
    try:
        if p.suffix.lower() == ".npy":
            arr = np.load(p, allow_pickle=False).astype(np.float64)
        elif p.suffix.lower() == ".png":
            from PIL import Image  # Pillow comes with the perception extra (torchvision)

            with Image.open(p) as im:
                if im.mode not in ("I;16", "I;16B", "I"):
                    raise InputError(where, f"expected a 16-bit single-channel PNG (millimetres), got mode {im.mode}")
                arr = np.asarray(im, dtype=np.float64) / 1000.0
        else:
            raise InputError(where, f"unsupported format {p.suffix!r} (expected .npy in metres or .png in mm)")
    except InputError:
        raise
    except (OSError, ValueError) as exc:
        raise InputError(where, f"unreadable ({' '.join(str(exc).split())})") from None
    if arr.ndim != 2:
        raise InputError(where, f"expected a 2-D depth image, got shape {arr.shape}")
    return np.asarray(arr, dtype=np.float64)


def load_camera(path: str | Path) -> dict[str, float]:
    """``fx, fy, cx, cy`` from a JSON file: a scene's ``camera`` block, or a bare object.

    Raises:
        InputError: missing, not JSON, or without the four numbers.
    """
    p = Path(path)
    where = f"--camera {p}"
    try:
        raw = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(where, "file not found") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(where, f"not a JSON file ({' '.join(str(exc).split())})") from None
    block = raw.get("camera", raw) if isinstance(raw, dict) else None
    if not isinstance(block, dict):
        raise InputError(where, "expected a JSON object with fx, fy, cx, cy (or a scene with a camera block)")
    out = {}
    for k in ("fx", "fy", "cx", "cy"):
        v = block.get(k)
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise InputError(where, f"camera {k!r} must be a number, got {v!r}")
        out[k] = float(v)
    return out
