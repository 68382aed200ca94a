"""Depth images: loading (16-bit PNG in millimetres, .npy in metres) and the box statistics.

The robust per-object depth (:func:`box_depth`) is the median of the valid pixels (finite,
> 0) inside the object's box for a solid object (a fruit, a stem), which fills its box. A leaf
or a pedicel fills little of its box, and the box median lands on what lies behind it: on 80
simulated canopies (runs/sim, ground-truth boxes) it was off by 0.97 m on average for leaves
and 1.1 m for pedicels. For those classes (:data:`FRONT_SURFACE_CLASSES`) the depth is the
median of the box's valid pixels within :data:`FRONT_BAND_M` of its 5th percentile, the
object's own front surface: mean errors 0.013 m and 0.022 m (fruits 0.009 m and stems 0.002 m
with the box median, 0.016 m and 0.024 m with the front band; docs/motion.md). An empty set
gives NaN, which the caller reports as ``bad_depth``. A fruit mostly hidden behind a leaf has a
visible box the leaf fills, so its box median is the leaf's depth: :func:`scene_depths`, which
sees every object of a scene, looks for such a fruit behind the leaf.
"""

from __future__ import annotations

import io
import struct
import zlib
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from motion.errors import DepthError
from perception.image_io import MAX_IMAGE_FILE_BYTES, ImageBoundsError, check_image_size, load_npy_bounded
from perception.relations.depth import fruit_depths_m

FloatArray = NDArray[np.float64]
_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

#: Classes that fill little of their box: their depth is their box's front surface.
FRONT_SURFACE_CLASSES: frozenset[str] = frozenset({"leaf", "pedicel"})
FRONT_BAND_M = 0.10  # depths within this of the box's 5th percentile are the front surface
FRONT_PERCENTILE = 5.0


def load_depth_image(path: Path) -> FloatArray:
    """The depth image at ``path`` as a read-only (H, W) array in metres.

    ``.png`` must be single-channel 16-bit (millimetres; 0 = no reading);
    ``.npy`` must hold a 2-D float array in metres. Either is refused, from its header and before
    it is decoded, past :mod:`perception.image_io`'s bounds (4096 x 4096 px).

    Raises:
        DepthError: the file is missing, unreadable, has the wrong format, or its header declares
            more than the bounds.
    """
    where = f"depth_image {path}"
    if not path.is_file():
        raise DepthError("file not found", where)
    suffix = path.suffix.lower()
    try:
        depth_m: FloatArray
        if suffix == ".npy":  # the header's shape checked before the data are read
            depth_m = load_npy_bounded(path, where).astype(np.float64)
        elif suffix == ".png":
            size = path.stat().st_size
            if size > MAX_IMAGE_FILE_BYTES:
                raise DepthError(f"the file has {size:,} bytes; at most {MAX_IMAGE_FILE_BYTES:,} are read", where)
            depth_m = _read_png16(path.read_bytes(), where).astype(np.float64) / 1000.0
        else:
            raise DepthError(f"unsupported format {suffix!r} (expected .png or .npy)", where)
    except DepthError:
        raise
    except ImageBoundsError as exc:  # over the bounds, or not an array: one DepthError line
        raise DepthError(exc.problem, where) from None
    except (OSError, ValueError, zlib.error, struct.error) as exc:
        raise DepthError(f"unreadable ({' '.join(str(exc).split())})", where) from None
    if depth_m.ndim != 2:
        raise DepthError(f"expected a 2-D image, got shape {depth_m.shape}", where)
    depth_m.setflags(write=False)
    return depth_m


def _box_pixels(depth_m: FloatArray, bbox_px: tuple[float, float, float, float]) -> FloatArray:
    """The valid depths [m] (finite, > 0) inside ``bbox_px`` = (x1, y1, x2, y2)."""
    h, w = depth_m.shape
    x1, y1, x2, y2 = bbox_px
    c0, c1 = max(int(np.floor(x1)), 0), min(int(np.ceil(x2)), w)
    r0, r1 = max(int(np.floor(y1)), 0), min(int(np.ceil(y2)), h)
    if c1 <= c0 or r1 <= r0:
        return np.empty(0)
    patch = depth_m[r0:r1, c0:c1]
    return np.asarray(patch[np.isfinite(patch) & (patch > 0.0)], dtype=np.float64)


def box_median_depth(depth_m: FloatArray, bbox_px: tuple[float, float, float, float]) -> float:
    """Median depth [m] of the valid pixels inside ``bbox_px`` = (x1, y1, x2, y2); NaN if none."""
    valid = _box_pixels(depth_m, bbox_px)
    return float(np.median(valid)) if valid.size else float("nan")


def box_front_depth(depth_m: FloatArray, bbox_px: tuple[float, float, float, float]) -> float:
    """Depth [m] of the nearest surface in ``bbox_px``: the median of the valid pixels within
    :data:`FRONT_BAND_M` of their :data:`FRONT_PERCENTILE`-th percentile; NaN if none."""
    valid = _box_pixels(depth_m, bbox_px)
    if not valid.size:
        return float("nan")
    front = valid[valid <= np.percentile(valid, FRONT_PERCENTILE) + FRONT_BAND_M]
    return float(np.median(front))


def box_depth(depth_m: FloatArray, bbox_px: tuple[float, float, float, float], cls: str) -> float:
    """An object's depth [m] from the depth image: :func:`box_front_depth` for the classes of
    :data:`FRONT_SURFACE_CLASSES`, else :func:`box_median_depth` (module docstring)."""
    if cls in FRONT_SURFACE_CLASSES:
        return box_front_depth(depth_m, bbox_px)
    return box_median_depth(depth_m, bbox_px)


def scene_depths(depth_m: FloatArray, boxes_px: Sequence[tuple[float, float, float, float]],
                 classes: Sequence[str]) -> list[float]:
    """Every object's depth [m] (NaN where none): :func:`box_depth`, except for a fruit whose box
    median another object's depth explains (a leaf filling a mostly hidden fruit's visible box),
    which is looked for behind it with the geometric relation source's rule and thresholds
    (:func:`perception.relations.depth.fruit_depths_m`): the arm approaches the fruit, not the leaf."""
    depths = [box_depth(depth_m, box, cls) for box, cls in zip(boxes_px, classes, strict=True)]
    return fruit_depths_m(depth_m, boxes_px, classes, depths)


def _read_png16(data: bytes, where: str = "depth_image") -> NDArray[np.uint16]:
    """Decode a non-interlaced 16-bit greyscale PNG (all five row filters).

    The size its ``IHDR`` declares is checked against :mod:`perception.image_io`'s bounds before
    anything is inflated, and the image data are inflated no further than that size (a 124 KB
    file cannot inflate to 741 MB).
    """
    if not data.startswith(_PNG_SIGNATURE):
        raise ValueError("not a PNG file")
    pos, idat, header = 8, bytearray(), None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
    if header is None:
        raise ValueError("PNG has no IHDR chunk")
    width, height, bit_depth, colour, _, _, interlace = header
    if bit_depth != 16 or colour != 0 or interlace != 0:
        raise ValueError(
            f"PNG must be 16-bit greyscale, non-interlaced (got depth {bit_depth}, colour {colour})"
        )
    check_image_size(width, height, where)
    stride = 2 * width
    inflate = zlib.decompressobj()
    raw = np.frombuffer(inflate.decompress(bytes(idat), height * (stride + 1) + 1), dtype=np.uint8)
    if raw.size != height * (stride + 1):
        raise ValueError("PNG image data has the wrong size")
    rows = raw.reshape(height, stride + 1)
    if np.any(rows[:, 0] >= 3):  # Average and Paeth undo byte by byte: Pillow's C decoder when it is installed
        decoded = _pillow_png16(data, width, height)
        if decoded is not None:
            return decoded
    out = np.zeros((height, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.int32)
    for r in range(height):
        kind, line = rows[r, 0], rows[r, 1:].astype(np.int32)
        if kind == 0:
            cur = line
        elif kind == 1:
            cur = _undo_sub(line, np.zeros(stride, dtype=np.int32), 0)
        elif kind == 2:
            cur = (line + prev) & 0xFF
        elif kind in (3, 4):
            cur = _undo_sub(line, prev, int(kind))
        else:
            raise ValueError(f"unknown PNG filter type {kind}")
        out[r] = cur
        prev = cur
    return out.view(">u2").astype(np.uint16)


def _pillow_png16(data: bytes, width: int, height: int) -> NDArray[np.uint16] | None:
    """The PNG decoded by Pillow (None when Pillow is not installed). Called only once the image data
    inflated to exactly the size the header declares, so Pillow never holds more than that; the
    pure-numpy decoder below stays for installs without it (a 4096 x 4096 Paeth-filtered PNG takes it
    minutes, Pillow about a second: BENCHMARKS.md, "The largest accepted image")."""
    try:
        from PIL import Image
    except ImportError:
        return None
    with Image.open(io.BytesIO(data)) as im:
        im.load()
        arr = np.asarray(im)
    if arr.shape != (height, width):
        raise ValueError(f"PNG decodes to shape {arr.shape}, not ({height}, {width})")
    return arr.astype(np.uint16)


def _undo_sub(line: NDArray[np.int32], prev: NDArray[np.int32], kind: int) -> NDArray[np.int32]:
    """Sequential PNG filters (1 Sub, 3 Average, 4 Paeth) with 2 bytes per pixel."""
    if kind == 1:
        # Sub: a cumulative sum per byte lane (bpp = 2) modulo 256.
        cur = np.empty_like(line)
        for lane in (0, 1):
            cur[lane::2] = np.cumsum(line[lane::2]) & 0xFF
        return cur
    vals = [0] * line.size
    up = prev.tolist()
    for i, x in enumerate(line.tolist()):
        a = vals[i - 2] if i >= 2 else 0
        b = up[i]
        if kind == 3:
            vals[i] = (x + (a + b) // 2) & 0xFF
        else:
            c = up[i - 2] if i >= 2 else 0
            p = a + b - c
            pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
            vals[i] = (x + pred) & 0xFF
    return np.array(vals, dtype=np.int32)
