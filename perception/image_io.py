"""Reading images and array files within documented bounds: the size is checked before any decoding.

Every place that opens an image (``sgg predict``, training and evaluation samples, a sim
bundle's ``rgb.png``, a depth PNG, an SGG-Benchmark image whose size undoes the network resize)
goes through this module, so a small file cannot declare, or inflate to, an image the machine
cannot hold (docs/threat-model.md, "Model files and images"):

* a PNG's size is read from its ``IHDR`` chunk and a JPEG's from its frame header (``SOFn``),
  without decoding a pixel; any other format from the header Pillow reads on ``Image.open``
  (which decodes nothing either);
* an image is refused, with one line (:class:`ImageBoundsError`, exit 2), when it has more than
  :data:`MAX_IMAGE_PIXELS` pixels, a side longer than :data:`MAX_IMAGE_SIDE_PX`, a side of 0, or
  a file larger than :data:`MAX_IMAGE_FILE_BYTES`;
* a ``.npy`` array (a bundle's depth and segmentation) is checked from its header the same way
  before it is read (:func:`load_npy_bounded`).

The bounds: 4096 x 4096 = 16.8 Mpx holds a 12 Mpx greenhouse photograph (Laboro's 3024 x 4032)
and anything the simulator renders (at most 3840 x 2160); the largest accepted image loads as a
float tensor in about 0.2 GB (BENCHMARKS.md, "The largest accepted image").
"""

from __future__ import annotations

import struct
import tokenize
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, BinaryIO

import numpy as np

from agrilogic.errors import InputError

if TYPE_CHECKING:
    from PIL.Image import Image as PilImage

#: The most pixels (width x height) an image may have: 4096 x 4096.
MAX_IMAGE_PIXELS = 4096 * 4096
#: The longest side [px] an image may have.
MAX_IMAGE_SIDE_PX = 16384
#: The largest image file [bytes] read at all (256 MiB).
MAX_IMAGE_FILE_BYTES = 256 * 1024 * 1024

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
# JPEG start-of-frame markers (every SOFn except DHT C4, JPG C8 and DAC CC)
_SOF_MARKERS = frozenset({0xC0, 0xC1, 0xC2, 0xC3, 0xC5, 0xC6, 0xC7, 0xC9, 0xCA, 0xCB, 0xCD, 0xCE, 0xCF})
# markers that stand alone (no length field): TEM, RST0-7, SOI
_STANDALONE = frozenset({0x01, *range(0xD0, 0xD9)})


_NPY_ERRORS = (OSError, ValueError, SyntaxError, TypeError, KeyError, EOFError, RecursionError, tokenize.TokenError)


class ImageBoundsError(InputError):
    """An image or array file is unreadable, or larger than the documented bounds (exit 2)."""


@dataclass(frozen=True)
class ImageHeader:
    """What an image file's header declares.

    Attributes:
        width_px: the declared width [px].
        height_px: the declared height [px].
        format: ``PNG``, ``JPEG`` or the format Pillow names.
    """

    width_px: int
    height_px: int
    format: str


def check_image_size(width_px: int, height_px: int, where: str) -> None:
    """Refuse a declared size outside the bounds (module docstring).

    Raises:
        ImageBoundsError: a side of 0, a side over :data:`MAX_IMAGE_SIDE_PX`, or more than
            :data:`MAX_IMAGE_PIXELS` pixels.
    """
    if width_px <= 0 or height_px <= 0:
        raise ImageBoundsError(where, f"the header declares an empty image ({width_px} x {height_px} px)")
    if max(width_px, height_px) > MAX_IMAGE_SIDE_PX or width_px * height_px > MAX_IMAGE_PIXELS:
        raise ImageBoundsError(where, f"the header declares {width_px} x {height_px} px "
                                      f"({width_px * height_px / 1e6:.1f} Mpx); at most {MAX_IMAGE_PIXELS:,} px "
                                      f"(4096 x 4096) and {MAX_IMAGE_SIDE_PX} px a side are read: downscale it")


def _check_file(path: Path, where: str) -> None:
    try:
        size = path.stat().st_size
    except FileNotFoundError:
        raise ImageBoundsError(where, "image not found") from None
    except OSError as exc:
        raise ImageBoundsError(where, f"cannot read image ({exc.strerror})") from None
    if not path.is_file():
        raise ImageBoundsError(where, "not a regular file")
    if size > MAX_IMAGE_FILE_BYTES:
        raise ImageBoundsError(where, f"the file has {size:,} bytes; at most {MAX_IMAGE_FILE_BYTES:,} are read")


def png_header(head: bytes) -> tuple[int, int] | None:
    """(width, height) [px] from a PNG's first 24 bytes; None when they are not a PNG's.

    Raises:
        ValueError: a PNG signature whose first chunk is not a well-formed ``IHDR``.
    """
    if not head.startswith(_PNG_SIGNATURE):
        return None
    if len(head) < 24 or head[12:16] != b"IHDR":
        raise ValueError("a PNG whose first chunk is not IHDR")
    width, height = struct.unpack(">II", head[16:24])
    return int(width), int(height)


def _jpeg_header(f: BinaryIO) -> tuple[int, int]:
    """(width, height) [px] from a JPEG's frame header, walking the segments before it."""
    f.seek(2)
    while True:
        byte = f.read(1)
        if not byte:
            raise ValueError("a JPEG that ends before its frame header")
        if byte != b"\xff":
            raise ValueError("a JPEG segment does not start with a marker")
        marker = 0xFF
        while marker == 0xFF:  # fill bytes
            b = f.read(1)
            if not b:
                raise ValueError("a JPEG that ends before its frame header")
            marker = b[0]
        if marker in _STANDALONE:
            continue
        if marker in (0xD9, 0xDA):
            raise ValueError("a JPEG with no frame header before its image data")
        raw = f.read(2)
        if len(raw) < 2:
            raise ValueError("a truncated JPEG segment")
        (length,) = struct.unpack(">H", raw)
        if length < 2:
            raise ValueError("a JPEG segment with a length below 2")
        if marker in _SOF_MARKERS:
            body = f.read(5)
            if len(body) < 5:
                raise ValueError("a truncated JPEG frame header")
            height, width = struct.unpack(">HH", body[1:5])
            return int(width), int(height)
        f.seek(length - 2, 1)


def read_header(path: str | Path, where: str | None = None) -> ImageHeader:
    """The image size an image file declares, read from its header alone (no pixel decoded).

    Raises:
        ImageBoundsError: a missing or oversized file, or a header that cannot be read.
    """
    p = Path(path)
    where = where or str(p)
    _check_file(p, where)
    try:
        with p.open("rb") as f:
            head = f.read(24)
            size = png_header(head)
            if size is not None:
                return ImageHeader(*size, "PNG")
            if head.startswith(b"\xff\xd8"):
                return ImageHeader(*_jpeg_header(f), "JPEG")
    except (OSError, ValueError, struct.error) as exc:
        raise ImageBoundsError(where, f"cannot read image ({' '.join(str(exc).split())})") from None
    im = _pillow_open(p, where)  # another format: Pillow reads its header only
    with im:
        return ImageHeader(int(im.size[0]), int(im.size[1]), str(im.format))


def _pillow_open(p: Path, where: str) -> PilImage:
    from PIL import Image, UnidentifiedImageError

    try:
        with warnings.catch_warnings():  # our own bound, checked by the caller, is below Pillow's
            warnings.simplefilter("ignore", Image.DecompressionBombWarning)
            return Image.open(p)
    except Image.DecompressionBombError as exc:
        raise ImageBoundsError(where, f"the header declares too large an image ({exc})") from None
    except (UnidentifiedImageError, OSError, ValueError, SyntaxError, struct.error, EOFError) as exc:
        raise ImageBoundsError(where, f"cannot read image ({' '.join(str(exc).split())})") from None


def checked_header(path: str | Path, where: str | None = None) -> ImageHeader:
    """:func:`read_header`, and its size within the bounds (:func:`check_image_size`)."""
    header = read_header(path, where)
    check_image_size(header.width_px, header.height_px, where or str(path))
    return header


def read_rgb(path: str | Path, where: str | None = None) -> np.ndarray:
    """An image file as an (H, W, 3) uint8 array, after its header passed the bounds.

    Raises:
        ImageBoundsError: missing, unreadable, truncated, or larger than the bounds.
    """
    from PIL import Image

    p = Path(path)
    where = where or str(p)
    header = checked_header(p, where)
    im = _pillow_open(p, where)
    try:
        with im:
            if (im.size[0], im.size[1]) != (header.width_px, header.height_px):
                raise ImageBoundsError(where, f"Pillow reads {im.size[0]} x {im.size[1]} px where the header "
                                              f"declares {header.width_px} x {header.height_px}")
            arr = np.asarray(im.convert("RGB"), dtype=np.uint8)
    except ImageBoundsError:
        raise
    except (OSError, ValueError, SyntaxError, struct.error, EOFError, Image.DecompressionBombError) as exc:
        raise ImageBoundsError(where, f"cannot decode image ({' '.join(str(exc).split())})") from None
    if arr.ndim != 3 or arr.shape[2] != 3:
        raise ImageBoundsError(where, f"decoded to shape {arr.shape}, not (H, W, 3)")
    return arr


def load_npy_bounded(path: str | Path, where: str | None = None, max_elements: int = MAX_IMAGE_PIXELS) -> np.ndarray:
    """A ``.npy`` array (no pickles) whose header declares at most ``max_elements`` numbers.

    Raises:
        ImageBoundsError: missing, unreadable, a pickled object array, or too many elements.
    """
    p = Path(path)
    where = where or str(p)
    try:
        with p.open("rb") as f:
            version = np.lib.format.read_magic(f)
            read = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
            shape, _, dtype = read(f)  # the header only: no data read yet
    except FileNotFoundError:
        raise ImageBoundsError(where, "file not found") from None
    except _NPY_ERRORS as exc:  # numpy parses the header as a Python literal: tokenizer errors too
        raise ImageBoundsError(where, f"unreadable: not a .npy array ({' '.join(str(exc).split())})") from None
    count = int(np.prod(shape, dtype=np.int64)) if shape else 1
    if dtype.hasobject:
        raise ImageBoundsError(where, "an object array (pickles are never loaded)")
    if count > max_elements:
        raise ImageBoundsError(where, f"the header declares shape {tuple(shape)} ({count:,} elements); "
                                      f"at most {max_elements:,} are read")
    try:
        return np.asarray(np.load(p, allow_pickle=False))
    except _NPY_ERRORS as exc:
        raise ImageBoundsError(where, f"cannot read array ({' '.join(str(exc).split())})") from None
