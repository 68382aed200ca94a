"""Image messages to arrays and back: ``sensor_msgs/Image`` and ``sensor_msgs/CompressedImage``.

Colour: ``rgb8``, ``bgr8``, ``rgba8``, ``bgra8``, ``mono8``, or a compressed JPEG / PNG. Depth:
``16UC1`` / ``mono16`` in millimetres (the RealSense convention), ``32FC1`` in metres, a 16-bit PNG
(``CompressedImage``), or image_transport's ``compressedDepth`` PNG (its 12-byte header skipped).
Depth comes back in metres, float32, 0 = no return (NaN and inf also become 0). Messages are read
by attribute, so any deserialised message object (rosbags, mcap-ros2-support, rclpy) works.
"""

from __future__ import annotations

import io
from typing import TYPE_CHECKING, Literal, Protocol

import numpy as np
from numpy.typing import DTypeLike, NDArray

from agrilogic.errors import InputError

if TYPE_CHECKING:
    from PIL.Image import Image
    from typing_extensions import TypeIs

COLOUR_ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8", "mono8")
DEPTH_ENCODINGS = ("16UC1", "mono16", "32FC1")
_CHANNELS = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1}
#: image_transport's compressedDepth plugin puts a 12-byte ConfigHeader before the PNG.
_COMPRESSED_DEPTH_HEADER = 12
_PNG = b"\x89PNG\r\n\x1a\n"


class ImageMessage(Protocol):
    """A ``sensor_msgs/Image`` as a deserialiser builds it (read by attribute; ``is_bigendian`` optional)."""

    height: int
    width: int
    encoding: str
    step: int
    data: bytes | NDArray[np.uint8]


class CompressedImageMessage(Protocol):
    """A ``sensor_msgs/CompressedImage`` (read by attribute)."""

    format: str
    data: bytes | NDArray[np.uint8]


#: Either image message.
AnyImageMessage = ImageMessage | CompressedImageMessage
#: The fields of a raw ``sensor_msgs/Image`` (:func:`colour_fields`, :func:`depth_fields`).
ImageFields = dict[str, int | str | NDArray[np.uint8]]


def is_compressed(msg: AnyImageMessage) -> TypeIs[CompressedImageMessage]:
    return hasattr(msg, "format") and not hasattr(msg, "encoding")


def check_encoding(msg: AnyImageMessage, topic: str, depth: bool) -> None:
    """Raise InputError naming ``topic`` for an encoding this reader does not know."""
    if is_compressed(msg):
        fmt = str(msg.format).lower()
        if not any(k in fmt for k in ("jpeg", "jpg", "png")):
            raise InputError(topic, f"unknown compressed format {msg.format!r} (expected jpeg or png)")
        if depth and "jpeg" in fmt:
            raise InputError(topic, "a JPEG depth image (lossy): record depth raw, as 16-bit PNG or compressedDepth")
        return
    known = DEPTH_ENCODINGS if depth else COLOUR_ENCODINGS
    if msg.encoding not in known:
        kind = "depth" if depth else "colour"
        raise InputError(topic, f"unknown {kind} encoding {msg.encoding!r} (expected one of: {', '.join(known)})")


def image_size(msg: AnyImageMessage) -> tuple[int, int] | None:
    """(width, height) of a raw image; None for a compressed one (known only once decoded)."""
    return None if is_compressed(msg) else (int(msg.width), int(msg.height))


def _raw(msg: ImageMessage, topic: str, dtype: DTypeLike, channels: int) -> np.ndarray:
    h, w = int(msg.height), int(msg.width)
    data = np.frombuffer(bytes(msg.data) if not isinstance(msg.data, np.ndarray) else msg.data.tobytes(),
                         dtype=np.uint8)
    itemsize = np.dtype(dtype).itemsize
    step = int(msg.step) or w * channels * itemsize
    if step < w * channels * itemsize or data.size < step * h:
        raise InputError(topic, f"image data of {data.size} bytes is too short for {w}x{h} at step {step}")
    rows = data[: step * h].reshape(h, step)[:, : w * channels * itemsize]
    order: Literal[">", "<"] = ">" if int(getattr(msg, "is_bigendian", 0)) else "<"
    arr: np.ndarray = np.ascontiguousarray(rows).view(np.dtype(dtype).newbyteorder(order) if itemsize > 1 else dtype)
    return arr.reshape(h, w, channels) if channels > 1 else arr.reshape(h, w)


def _pil(data: bytes, topic: str) -> Image:
    from PIL import Image as PilImage
    from PIL import UnidentifiedImageError  # the sim/perception extras bring pillow

    try:
        im = PilImage.open(io.BytesIO(data))
        im.load()
    except (UnidentifiedImageError, OSError) as exc:
        raise InputError(topic, f"cannot decode the compressed image ({exc})") from None
    return im


def colour_array(msg: AnyImageMessage, topic: str) -> np.ndarray:
    """An RGB uint8 (H, W, 3) array of a colour image message."""
    check_encoding(msg, topic, depth=False)
    if is_compressed(msg):
        return np.asarray(_pil(bytes(msg.data), topic).convert("RGB"), dtype=np.uint8)
    arr = _raw(msg, topic, np.uint8, _CHANNELS[msg.encoding])
    if msg.encoding == "mono8":
        return np.repeat(arr[:, :, None], 3, axis=2)
    rgb = arr[:, :, :3]
    return np.ascontiguousarray(rgb[:, :, ::-1] if msg.encoding.startswith("bgr") else rgb)


def depth_array_m(msg: AnyImageMessage, topic: str) -> np.ndarray:
    """A float32 (H, W) depth image in metres (0 = no return) of a depth image message."""
    check_encoding(msg, topic, depth=True)
    if is_compressed(msg):
        data = bytes(msg.data)
        if "compresseddepth" in str(msg.format).lower() and not data.startswith(_PNG):
            data = data[_COMPRESSED_DEPTH_HEADER:]
        im = _pil(data, topic)
        arr = np.asarray(im)
        if arr.ndim != 2 or arr.dtype.kind not in "ui" or im.mode not in ("I;16", "I;16B", "I;16L", "I"):
            raise InputError(topic, f"a compressed depth image must be a single-channel 16-bit PNG, got mode {im.mode}")
        return (arr.astype(np.float32) / 1000.0).astype(np.float32)
    if msg.encoding == "32FC1":
        arr = _raw(msg, topic, np.float32, 1).astype(np.float32)
        return np.where(np.isfinite(arr) & (arr > 0), arr, 0.0).astype(np.float32)
    return (_raw(msg, topic, np.uint16, 1).astype(np.float32) / 1000.0).astype(np.float32)


def colour_fields(rgb: np.ndarray) -> ImageFields:
    """The fields of an ``rgb8`` sensor_msgs/Image of ``rgb`` (uint8, (H, W, 3))."""
    h, w = rgb.shape[:2]
    return {"height": h, "width": w, "encoding": "rgb8", "is_bigendian": 0, "step": 3 * w,
            "data": np.ascontiguousarray(rgb, dtype=np.uint8).reshape(-1)}


def depth_fields(depth_m: np.ndarray, encoding: str = "16UC1") -> ImageFields:
    """The fields of a depth sensor_msgs/Image: ``16UC1`` [mm] (rounded, clipped to 65535) or ``32FC1`` [m]."""
    h, w = depth_m.shape
    if encoding == "32FC1":
        data = np.ascontiguousarray(depth_m, dtype="<f4").view(np.uint8).reshape(-1)
        return {"height": h, "width": w, "encoding": "32FC1", "is_bigendian": 0, "step": 4 * w, "data": data}
    if encoding != "16UC1":
        raise InputError("--depth-encoding", f"unknown depth encoding {encoding!r} (expected 16UC1 or 32FC1)")
    mm = np.clip(np.rint(np.nan_to_num(depth_m, nan=0.0, posinf=0.0) * 1000.0), 0, 65535).astype("<u2")
    return {"height": h, "width": w, "encoding": "16UC1", "is_bigendian": 0, "step": 2 * w,
            "data": np.ascontiguousarray(mm).view(np.uint8).reshape(-1)}


def resample_depth(depth_m: np.ndarray, depth_k: tuple[float, float, float, float], colour_k: tuple[float, ...],
                   size: tuple[int, int]) -> np.ndarray:
    """A depth image re-sampled (nearest) onto the colour image's pixel grid, both cameras sharing
    their optical centre (an aligned depth stream at another resolution).

    ``depth_k`` / ``colour_k``: (fx, fy, cx, cy) [px]; ``size``: the colour (width, height).
    """
    w, h = size
    fxd, fyd, cxd, cyd = depth_k
    fxc, fyc, cxc, cyc = colour_k[:4]
    u = np.rint((np.arange(w) - cxc) / fxc * fxd + cxd).astype(int)
    v = np.rint((np.arange(h) - cyc) / fyc * fyd + cyd).astype(int)
    hd, wd = depth_m.shape
    inside = (v[:, None] >= 0) & (v[:, None] < hd) & (u[None, :] >= 0) & (u[None, :] < wd)
    out = depth_m[np.clip(v, 0, hd - 1)[:, None], np.clip(u, 0, wd - 1)[None, :]]
    return np.where(inside, out, 0.0).astype(np.float32)
