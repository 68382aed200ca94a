"""Camera intrinsics/extrinsics and back-projection (Eqs. 24-25)."""

from __future__ import annotations

import numpy as np
import pytest

from agrilogic.errors import AgrilogicError, InputError
from motion.camera import D435I_1280X720, Camera, Intrinsics, back_project, camera_from_scene
from motion.errors import CameraError

T_LOOK = [[0.0, -0.564642, 0.825336, 0.062743], [-1.0, 0.0, 0.0, 0.0],
          [0.0, -0.825336, -0.564642, 1.450591], [0.0, 0.0, 0.0, 1.0]]


def test_back_project_is_d_times_k_inverse_u() -> None:
    k = D435I_1280X720.K
    u, v, d = 812.0, 301.5, 0.55
    expected = d * np.linalg.inv(k) @ np.array([u, v, 1.0])
    assert np.allclose(back_project(u, v, d, D435I_1280X720), expected)


def test_principal_point_lies_on_the_optical_axis() -> None:
    p = back_project(640.0, 360.0, 0.7, D435I_1280X720)
    assert np.allclose(p, [0.0, 0.0, 0.7])


def test_to_base_applies_the_homogeneous_transform_and_projects_back() -> None:
    cam = Camera(D435I_1280X720, T_LOOK)
    p_c = back_project(900.0, 200.0, 0.8, cam.intrinsics)
    p_b = cam.to_base(p_c)
    t = np.array(T_LOOK)
    assert np.allclose(p_b, (t @ np.append(p_c, 1.0))[:3])
    # Project the base point back into the image: the same pixel and depth.
    p_back = np.linalg.inv(t) @ np.append(p_b, 1.0)
    uvw = cam.intrinsics.K @ p_back[:3]
    assert np.allclose(uvw[:2] / uvw[2], [900.0, 200.0]) and np.isclose(p_back[2], 0.8)
    assert np.allclose(cam.z_base, t[:3, 2])


def test_arrays_are_read_only() -> None:
    cam = Camera(D435I_1280X720, T_LOOK)
    with pytest.raises(ValueError):
        cam.T_base_camera[0, 0] = 2.0
    with pytest.raises(ValueError):
        back_project(1.0, 2.0, 3.0, D435I_1280X720)[0] = 0.0


def test_missing_camera_uses_the_default_intrinsics_and_head_pose() -> None:
    cam = camera_from_scene({"objects": []}, np.array(T_LOOK))
    assert cam.source == "head_link" and cam.intrinsics == D435I_1280X720
    partial = camera_from_scene({"camera": {"fx": 600.0, "fy": 600.0}}, np.array(T_LOOK))
    assert partial.intrinsics.fx == 600.0 and partial.intrinsics.width == 1280
    assert partial.source == "head_link"


@pytest.mark.parametrize(
    ("block", "fragment"),
    [
        ("not a dict", "must be an object"),
        ({"fx": "915"}, "camera.fx must be a number"),
        ({"fx": -1.0}, "positive focal length"),
        ({"width": 12.5}, "integer pixel count"),
        ({"width": 0}, "image size must be positive"),
        ({"T_base_camera": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}, "must be 4x4"),
        ({"T_base_camera": [["a"] * 4] * 4}, "not a numeric 4x4"),
        ({"T_base_camera": [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}, "rotation"),
        ({"T_base_camera": [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]}, "last row"),
        ({"T_base_camera": [[float("nan")] * 4] * 4}, "NaN"),
    ],
)
def test_malformed_camera_gives_a_one_line_input_error(block: object, fragment: str) -> None:
    with pytest.raises(CameraError) as info:
        camera_from_scene({"camera": block}, np.array(T_LOOK))
    assert isinstance(info.value, InputError) and isinstance(info.value, AgrilogicError)
    assert fragment in str(info.value)
    assert "\n" not in info.value.one_line() and info.value.one_line().startswith("scene.camera")


def test_intrinsics_contains() -> None:
    intr = Intrinsics(640, 480, 500.0, 500.0, 320.0, 240.0)
    assert intr.contains(0, 0) and intr.contains(640, 480) and not intr.contains(641, 10)
