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
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agrilogic.errors import InputError

FRONT_SURFACE_CLASSES = frozenset({"leaf", "pedicel"})
FRONT_BAND_M = 0.10
FRONT_PERCENTILE = 5.0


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
