"""Image messages to arrays and back (the encodings are checked in tests/ros/test_frames.py on
whole recordings; here the conversions themselves)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from agrilogic.errors import InputError
from agrilogic.ros.images import colour_array, colour_fields, depth_array_m, depth_fields, resample_depth


def _msg(**fields: object) -> SimpleNamespace:
    return SimpleNamespace(**fields)


def test_16uc1_is_rounded_millimetres_clipped_and_no_return_is_zero() -> None:
    d = np.array([[0.0, 0.0004, 0.0016, 70.0], [np.nan, np.inf, 1.2344, 0.5]], np.float32)
    f = depth_fields(d, "16UC1")
    got = depth_array_m(_msg(**f), "/d")
    assert np.allclose(got, [[0.0, 0.0, 0.002, 65.535], [0.0, 0.0, 1.234, 0.5]], atol=1e-6)
    f32 = depth_fields(d, "32FC1")
    assert depth_array_m(_msg(**f32), "/d")[0].tolist() == pytest.approx([0.0, 0.0004, 0.0016, 70.0])


def test_row_padding_and_big_endian_depth() -> None:
    mm = np.array([[1000, 2000], [3000, 4000]], dtype=">u2")
    rows = np.zeros((2, 6), np.uint8)  # 4 bytes of pixels + 2 of padding per row
    rows[:, :4] = mm.view(np.uint8).reshape(2, 4)
    msg = _msg(height=2, width=2, encoding="16UC1", is_bigendian=1, step=6, data=rows.reshape(-1))
    assert depth_array_m(msg, "/d").tolist() == [[1.0, 2.0], [3.0, 4.0]]


def test_colour_layouts() -> None:
    rgb = np.arange(2 * 3 * 3, dtype=np.uint8).reshape(2, 3, 3)
    assert np.array_equal(colour_array(_msg(**colour_fields(rgb)), "/c"), rgb)
    bgra = np.concatenate([rgb[:, :, ::-1], np.full((2, 3, 1), 255, np.uint8)], axis=2)
    msg = _msg(height=2, width=3, encoding="bgra8", is_bigendian=0, step=12, data=bgra.reshape(-1))
    assert np.array_equal(colour_array(msg, "/c"), rgb)


def test_short_data_and_a_jpeg_depth_image_are_refused() -> None:
    with pytest.raises(InputError, match="/c: image data of 5 bytes is too short"):
        colour_array(_msg(height=2, width=2, encoding="rgb8", is_bigendian=0, step=6,
                          data=np.zeros(5, np.uint8)), "/c")
    with pytest.raises(InputError, match="/d: a JPEG depth image"):
        depth_array_m(_msg(format="jpeg", data=b""), "/d")
    with pytest.raises(InputError, match="/c: cannot decode the compressed image"):
        colour_array(_msg(format="png", data=b"\x89PNG broken"), "/c")


def test_resampling_a_half_size_aligned_depth_image() -> None:
    small = np.arange(4 * 8, dtype=np.float32).reshape(4, 8)
    out = resample_depth(small, (4.0, 4.0, 4.0, 2.0), (8.0, 8.0, 8.0, 4.0), (16, 8))
    assert out.shape == (8, 16)
    assert out[4, 8] == small[2, 4] and out[0, 0] == small[0, 0]
