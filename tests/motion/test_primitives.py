"""Approach and push geometry (Eqs. 26-28)."""

from __future__ import annotations

import numpy as np
import pytest

from motion.primitives import (
    Pose,
    approach_goal,
    camera_facing_rotation,
    displaced_point,
    push_direction,
    push_goals,
    straight_segment,
)

Z_B = np.array([0.825336, 0.0, -0.564642])


def test_camera_facing_rotation_points_the_tool_along_the_optical_axis() -> None:
    r = camera_facing_rotation(Z_B)
    assert np.allclose(r.T @ r, np.eye(3)) and np.isclose(np.linalg.det(r), 1.0)
    assert np.allclose(r[:, 2], Z_B / np.linalg.norm(Z_B))
    # x is "up" projected off the axis: no component along y for a yaw-free axis.
    assert abs(r[1, 0]) < 1e-12 and r[2, 0] > 0
    rolled = camera_facing_rotation(Z_B, roll_rad=np.pi / 2)
    assert np.allclose(rolled[:, 2], r[:, 2]) and np.allclose(rolled[:, 0], r[:, 1])


def test_vertical_axis_falls_back_to_base_x() -> None:
    r = camera_facing_rotation(np.array([0.0, 0.0, -1.0]))
    assert np.allclose(r.T @ r, np.eye(3)) and np.allclose(r[:, 0], [1.0, 0.0, 0.0])


def test_eq26_approach_point_is_offset_against_the_optical_axis() -> None:
    p_tar = np.array([0.55, -0.15, 1.1])
    goal = approach_goal(p_tar, camera_facing_rotation(Z_B), 0.1)
    z = Z_B / np.linalg.norm(Z_B)
    assert goal.label == "approach"
    assert np.allclose(goal.pose.p, p_tar - 0.1 * z)
    with pytest.raises(ValueError):
        approach_goal(p_tar, camera_facing_rotation(Z_B), 0.0)


def test_eq27_eq28_push_direction_and_displaced_point() -> None:
    p_tar, p_occ = np.array([0.6, -0.15, 1.1]), np.array([0.55, -0.05, 1.12])
    v = push_direction(p_occ, p_tar)
    assert np.isclose(np.linalg.norm(v), 1.0)
    assert np.allclose(v, (p_occ - p_tar) / np.linalg.norm(p_occ - p_tar))
    assert np.allclose(displaced_point(p_occ, v, 0.08), p_occ + 0.08 * v)
    pre, end, v2 = push_goals(p_occ, p_tar, camera_facing_rotation(Z_B), 0.08, 0.03)
    assert np.allclose(v2, v) and np.allclose(pre.pose.p, p_occ - 0.03 * v)
    assert np.allclose(end.pose.p, p_occ + 0.08 * v)
    # The push moves the occluder away from the target.
    assert np.linalg.norm(end.pose.p - p_tar) > np.linalg.norm(p_occ - p_tar)
    with pytest.raises(ValueError, match="coincide"):
        push_direction(p_tar, p_tar)
    with pytest.raises(ValueError, match="positive"):
        displaced_point(p_occ, v, -0.01)


def test_straight_segment_spacing_and_end_points() -> None:
    r = camera_facing_rotation(Z_B)
    a, b = Pose(r, [0.5, 0.0, 1.0]), Pose(r, [0.5, 0.105, 1.0])
    poses = straight_segment(a, b, 0.01)
    assert len(poses) == 12
    assert np.allclose(poses[0].p, a.p) and np.allclose(poses[-1].p, b.p)
    steps = np.linalg.norm(np.diff([p.p for p in poses], axis=0), axis=1)
    assert np.all(steps <= 0.01 + 1e-12)


def test_pose_is_checked_and_read_only() -> None:
    with pytest.raises(ValueError):
        Pose(np.ones((3, 3)), [0, 0, 0])
    pose = Pose(np.eye(3), [1, 2, 3])
    with pytest.raises(ValueError):
        pose.p[0] = 5.0
    assert pose.matrix[0, 3] == 1.0 and pose.to_json()["p_base_m"] == [1.0, 2.0, 3.0]
