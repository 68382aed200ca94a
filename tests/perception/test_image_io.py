"""Images and arrays within bounds: the size is read from the header and refused before any decoding."""

from __future__ import annotations

import io
import struct
import time
import zlib
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from agrilogic.cli.exit_codes import run_command
from perception.image_io import (
    MAX_IMAGE_PIXELS,
    ImageBoundsError,
    check_image_size,
    checked_header,
    load_npy_bounded,
    read_header,
    read_rgb,
)


def _chunk(kind: bytes, body: bytes) -> bytes:
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


def png_declaring(width: int, height: int, idat: bytes = b"") -> bytes:
    """A PNG whose IHDR declares width x height (8-bit RGB) and whose data are ``idat``."""
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + _chunk(b"IHDR", ihdr) + _chunk(b"IDAT", idat) + _chunk(b"IEND", b"")


def jpeg_bytes(width: int, height: int) -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", (width, height), (10, 200, 30)).save(buf, format="JPEG")
    return buf.getvalue()


def test_png_and_jpeg_sizes_come_from_the_header(tmp_path: Path) -> None:
    (tmp_path / "a.png").write_bytes(png_declaring(20000, 20000))  # 69 bytes that declare 400 Mpx
    assert len((tmp_path / "a.png").read_bytes()) < 80
    assert read_header(tmp_path / "a.png").width_px == 20000
    (tmp_path / "b.jpg").write_bytes(jpeg_bytes(33, 17))
    header = read_header(tmp_path / "b.jpg")
    assert (header.width_px, header.height_px, header.format) == (33, 17, "JPEG")
    Image.new("RGB", (5, 3)).save(tmp_path / "c.bmp")
    assert read_header(tmp_path / "c.bmp").width_px == 5  # another format: Pillow's header


def test_a_decompression_bomb_is_one_line_exit_2_before_decoding(tmp_path: Path) -> None:
    bomb = tmp_path / "bomb.png"
    bomb.write_bytes(png_declaring(20000, 20000))
    started = time.perf_counter()
    with pytest.raises(ImageBoundsError, match="declares 20000 x 20000 px") as exc:
        read_rgb(bomb)
    assert time.perf_counter() - started < 1.0
    assert "\n" not in exc.value.one_line()
    assert run_command(lambda: int(read_rgb(bomb).size)) == 2
    big = tmp_path / "big.png"  # 100 Mpx, declared: refused without decoding
    big.write_bytes(png_declaring(10000, 10000, zlib.compress(b"\x00" * 1000)))
    with pytest.raises(ImageBoundsError, match="at most"):
        read_rgb(big)


def test_the_largest_accepted_image_reads_and_one_pixel_more_does_not(tmp_path: Path) -> None:
    check_image_size(4096, 4096, "x")
    check_image_size(16384, 1024, "x")
    for w, h in ((4097, 4096), (16385, 1), (0, 10), (10, 0)):
        with pytest.raises(ImageBoundsError):
            check_image_size(w, h, "x")
    assert MAX_IMAGE_PIXELS == 4096 * 4096
    Image.new("RGB", (1, 1)).save(tmp_path / "one.png")
    assert read_rgb(tmp_path / "one.png").shape == (1, 1, 3)
    Image.new("L", (4, 2), 255).save(tmp_path / "grey.png")
    assert read_rgb(tmp_path / "grey.png").shape == (2, 4, 3)


@pytest.mark.parametrize("data", [b"", b"\x89PNG\r\n\x1a\n", b"\x89PNG\r\n\x1a\n" + b"\x00" * 30, b"\xff\xd8",
                                  b"\xff\xd8\xff\xda\x00\x02", b"\xff\xd8\xff\xe0\x00\x01", b"GIF89a", b"hello"])
def test_a_damaged_header_is_one_line(tmp_path: Path, data: bytes) -> None:
    (tmp_path / "x.img").write_bytes(data)
    with pytest.raises(ImageBoundsError) as exc:
        read_rgb(tmp_path / "x.img")
    assert "\n" not in exc.value.one_line()


def test_a_truncated_image_and_a_missing_file_are_one_line(tmp_path: Path) -> None:
    buf = io.BytesIO()
    Image.new("RGB", (64, 64), (1, 2, 3)).save(buf, format="PNG")
    (tmp_path / "t.png").write_bytes(buf.getvalue()[:60])
    with pytest.raises(ImageBoundsError, match="cannot"):
        read_rgb(tmp_path / "t.png")
    with pytest.raises(ImageBoundsError, match="not found"):
        checked_header(tmp_path / "none.png")
    with pytest.raises(ImageBoundsError, match="not a regular file"):
        checked_header(tmp_path)


def test_npy_arrays_are_checked_from_their_header(tmp_path: Path) -> None:
    np.save(tmp_path / "ok.npy", np.zeros((3, 4), np.float32))
    assert load_npy_bounded(tmp_path / "ok.npy").shape == (3, 4)
    with (tmp_path / "big.npy").open("wb") as f:  # a header declaring 10^10 elements, no data
        np.lib.format.write_array_header_1_0(f, {"descr": "<f4", "fortran_order": False, "shape": (100000, 100000)})
    with pytest.raises(ImageBoundsError, match="at most"):
        load_npy_bounded(tmp_path / "big.npy")
    np.save(tmp_path / "obj.npy", np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(ImageBoundsError, match="pickles"):
        load_npy_bounded(tmp_path / "obj.npy")
    (tmp_path / "junk.npy").write_bytes(b"junk")
    with pytest.raises(ImageBoundsError, match="not a .npy"):
        load_npy_bounded(tmp_path / "junk.npy")
