"""Depth images: the 16-bit PNG / .npy readers and the robust box statistic."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from motion.depth import FRONT_BAND_M, box_depth, box_front_depth, box_median_depth, load_depth_image, scene_depths
from motion.errors import DepthError


def _paeth(a: int, b: int, c: int) -> int:
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    return a if pa <= pb and pa <= pc else (b if pb <= pc else c)


def write_png16(path: Path, depth_mm: np.ndarray, filters: tuple[int, ...] = (0,)) -> None:
    """A minimal 16-bit greyscale PNG encoder; row r uses filters[r % len(filters)]."""
    h, w = depth_mm.shape
    raw = depth_mm.astype(">u2").tobytes()
    stride, rows, prev = 2 * w, bytearray(), [0] * (2 * w)
    for r in range(h):
        line = list(raw[r * stride:(r + 1) * stride])
        kind = filters[r % len(filters)]
        out = []
        for i, x in enumerate(line):
            a = line[i - 2] if i >= 2 else 0
            b, c = prev[i], (prev[i - 2] if i >= 2 else 0)
            pred = [0, a, b, (a + b) // 2, _paeth(a, b, c)][kind]
            out.append((x - pred) & 0xFF)
        rows += bytes([kind, *out])
        prev = line

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(
            ">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", w, h, 16, 0, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header)
                     + chunk(b"IDAT", zlib.compress(bytes(rows))) + chunk(b"IEND", b""))


@pytest.mark.parametrize("filters", [(0,), (1,), (2,), (3,), (4,), (0, 1, 2, 3, 4)])
def test_png16_round_trip_in_millimetres(tmp_path: Path, filters: tuple[int, ...]) -> None:
    rng = np.random.default_rng(3)
    mm = rng.integers(0, 65535, size=(7, 9)).astype(np.uint16)
    write_png16(tmp_path / "d.png", mm, filters)
    depth = load_depth_image(tmp_path / "d.png")
    assert depth.shape == (7, 9) and not depth.flags.writeable
    assert np.allclose(depth, mm / 1000.0)


@pytest.mark.parametrize("filters", [(3,), (4,), (0, 1, 2, 3, 4)])
def test_the_numpy_decoder_and_pillows_agree(tmp_path: Path, filters: tuple[int, ...],
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    from motion import depth as depth_module

    mm = np.random.default_rng(4).integers(0, 65535, size=(6, 11)).astype(np.uint16)
    write_png16(tmp_path / "d.png", mm, filters)
    with_pillow = load_depth_image(tmp_path / "d.png")
    monkeypatch.setattr(depth_module, "_pillow_png16", lambda *_args: None)  # an install without Pillow
    assert np.array_equal(load_depth_image(tmp_path / "d.png"), with_pillow)
    assert np.allclose(with_pillow, mm / 1000.0)


def test_npy_in_metres(tmp_path: Path) -> None:
    np.save(tmp_path / "d.npy", np.full((4, 5), 0.6))
    assert np.allclose(load_depth_image(tmp_path / "d.npy"), 0.6)


def test_box_median_ignores_invalid_pixels() -> None:
    depth = np.full((10, 10), 0.5)
    depth[2:5, 2:5] = [[0.0, np.nan, 0.61], [0.62, 0.0, 0.60], [np.inf, 0.0, 0.0]]
    assert box_median_depth(depth, (2, 2, 5, 5)) == pytest.approx(0.61)
    empty = np.zeros((10, 10))
    assert np.isnan(box_median_depth(empty, (0, 0, 10, 10)))
    assert np.isnan(box_median_depth(depth, (20, 20, 30, 30)))


def test_a_leaf_that_fills_little_of_its_box_gets_its_front_surface_not_the_film_behind() -> None:
    depth = np.full((40, 40), 2.60)  # the greenhouse film behind the row
    depth[5:35, 5:12] = 0.55  # a narrow, slanted leaf blade: a fifth of its box
    depth[5:35, 12:14] = np.linspace(0.55, 0.60, 30)[:, None]  # its curl, a little further back
    box = (5, 5, 40, 35)
    assert box_median_depth(depth, box) == pytest.approx(2.60)  # the film
    assert box_front_depth(depth, box) == pytest.approx(0.55, abs=0.03)
    assert box_depth(depth, box, "leaf") == box_front_depth(depth, box)
    assert box_depth(depth, box, "pedicel") == box_front_depth(depth, box)
    # a solid object keeps the box median: a leaf over a third of a fruit's box does not move it
    fruit = np.full((20, 20), 0.80)
    fruit[0:11, 0:11] = 0.62
    assert box_depth(fruit, (0, 0, 20, 20), "fruit") == pytest.approx(0.80)
    assert box_front_depth(fruit, (0, 0, 20, 20)) == pytest.approx(0.62)  # 0.80 lies beyond the band
    assert 0.62 + FRONT_BAND_M < 0.80
    assert np.isnan(box_depth(np.zeros((5, 5)), (0, 0, 5, 5), "leaf"))


@pytest.mark.parametrize(
    ("name", "content", "fragment"),
    [("missing.png", None, "file not found"), ("d.tiff", b"x", "unsupported format"),
     ("d.png", b"not a png", "not a PNG"), ("d.npy", b"garbage", "unreadable")],
)
def test_bad_depth_files_give_depth_errors(tmp_path: Path, name: str, content: bytes | None,
                                           fragment: str) -> None:
    if content is not None:
        (tmp_path / name).write_bytes(content)
    with pytest.raises(DepthError) as info:
        load_depth_image(tmp_path / name)
    assert fragment in str(info.value) and "\n" not in info.value.one_line()


def test_eight_bit_png_is_rejected(tmp_path: Path) -> None:
    path = tmp_path / "d.png"
    write_png16(path, np.zeros((2, 2), dtype=np.uint16))
    data = bytearray(path.read_bytes())
    data[24] = 8  # IHDR bit depth
    path.write_bytes(bytes(data))
    with pytest.raises(DepthError, match="16-bit"):
        load_depth_image(path)


def _png16_declaring(path: Path, width: int, height: int, idat: bytes) -> None:
    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)

    header = struct.pack(">IIBBBBB", width, height, 16, 0, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", idat) + chunk(b"IEND", b""))


def test_a_depth_png_is_bounded_from_its_header_and_never_inflates_past_it(tmp_path: Path) -> None:
    """Issue #31: a 124 KB depth PNG inflated to 741 MB before its size was checked."""
    bomb = zlib.compress(b"\x00" * (64 << 20), 9)  # 64 MiB of zeros in ~65 KB
    assert len(bomb) < 200_000
    _png16_declaring(tmp_path / "huge.png", 20000, 20000, bomb)  # declares 400 Mpx: refused from the header
    with pytest.raises(DepthError, match="20000 x 20000"):
        load_depth_image(tmp_path / "huge.png")
    _png16_declaring(tmp_path / "small.png", 64, 64, bomb)  # declares 64 x 64, inflates to 64 MiB: cut off
    with pytest.raises(DepthError, match="wrong size"):
        load_depth_image(tmp_path / "small.png")
    with (tmp_path / "big.npy").open("wb") as f:
        np.lib.format.write_array_header_1_0(f, {"descr": "<f4", "fortran_order": False, "shape": (50000, 50000)})
    with pytest.raises(DepthError, match="at most"):
        load_depth_image(tmp_path / "big.npy")


def test_a_fruit_a_leaf_hides_two_thirds_of_is_placed_behind_the_leaf_not_on_it() -> None:
    depth = np.full((100, 120), 1.0)
    vv, uu = np.mgrid[0:100, 0:120]
    depth[(uu + 0.5 - 60) ** 2 + (vv + 0.5 - 50) ** 2 <= 15 ** 2] = 0.5  # a fruit, r = 15 px
    depth[42:90, 52:100] = 0.45  # a leaf 5 cm in front of it: an L-shaped rim of the fruit is seen
    seen = np.isclose(depth, 0.5)
    ys, xs = np.nonzero(seen)
    fruit = (float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1))
    leaf = (52.0, 42.0, 100.0, 90.0)
    assert box_depth(depth, fruit, "fruit") == pytest.approx(0.45)  # alone, the box median is the leaf's
    assert scene_depths(depth, [fruit, leaf], ["fruit", "leaf"]) == pytest.approx([0.5, 0.45])
    # the same fruit without the leaf among the scene's objects keeps the box median: nothing explains it
    assert scene_depths(depth, [fruit], ["fruit"]) == pytest.approx([0.45])
