"""Message values: rotations as quaternions, the camera info's K and P, CDR that deserialises."""

from __future__ import annotations

import numpy as np
import pytest

from agrilogic.ros import messages as m


def _rot(axis: int, a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    i, j = [k for k in range(3) if k != axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def _matrix(q: object) -> np.ndarray:
    x, y, z, w = (getattr(q, k) for k in "xyzw")
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


@pytest.mark.parametrize("r", [np.eye(3), _rot(0, 2.5), _rot(1, -1.2), _rot(2, np.pi),
                               _rot(0, 0.3) @ _rot(1, 2.0) @ _rot(2, -2.9)])
def test_quaternions_give_back_the_rotation(r: np.ndarray) -> None:
    q = m.quaternion(r)
    assert np.allclose(_matrix(q), r, atol=1e-9)


def test_camera_info_and_a_cdr_round_trip() -> None:
    info = m.camera_info(5 * 10**9 + 7, "cam", 320, 180, 160.0, 161.0, 159.5, 89.5)
    back = m.typestore().deserialize_cdr(m.serialize(info), "sensor_msgs/msg/CameraInfo")
    assert (back.width, back.height, back.header.frame_id) == (320, 180, "cam")
    assert (back.header.stamp.sec, back.header.stamp.nanosec) == (5, 7)
    assert back.k.tolist() == [160.0, 0, 159.5, 0, 161.0, 89.5, 0, 0, 1]
    assert back.p.tolist()[:7] == [160.0, 0, 159.5, 0, 0, 161.0, 89.5]
    assert m.duration_msg(1.25).sec == 1 and m.duration_msg(1.25).nanosec == 250_000_000
