"""Tilted tool orientations and the leaf-crossing estimate (motion/tilt.py)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from motion.camera import camera_from_scene
from motion.primitives import camera_facing_rotation
from motion.scene3d import reconstruct
from motion.tilt import TOOL_TILTS_DEG, leaves_crossed, tilted_orientations

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_camera_facing_orientation_comes_first_and_each_tilt_gives_four_sides() -> None:
    R = camera_facing_rotation(np.array([1.0, 0.0, -0.3]))  # noqa: N806
    out = tilted_orientations(R, (15.0, 30.0))
    names = [n for n, _ in out]
    assert names[0] == "camera" and np.allclose(out[0][1], R)
    assert names[1:] == [f"tilt{t}_{s}" for t in (15, 30) for s in ("below", "above", "right", "left")]
    for name, rot in out[1:]:
        assert np.allclose(rot.T @ rot, np.eye(3), atol=1e-9) and np.linalg.det(rot) == pytest.approx(1)
        tilt = float(name.split("_")[0].removeprefix("tilt"))
        angle = np.degrees(np.arccos(np.clip(rot[:, 2] @ R[:, 2], -1, 1)))
        assert angle == pytest.approx(tilt)


def test_the_side_names_say_where_the_tcp_comes_from() -> None:
    R = camera_facing_rotation(np.array([1.0, 0.0, 0.0]))  # looking along base +x  # noqa: N806
    axes = {n: rot[:, 2] for n, rot in tilted_orientations(R, (30.0,))}
    p_tar = np.zeros(3)
    tcp = {n: p_tar - 0.1 * z for n, z in axes.items()}  # Eq. (26) with the tilted axis
    assert tcp["tilt30_below"][2] < 0 < tcp["tilt30_above"][2]
    assert tcp["tilt30_right"][1] < 0 < tcp["tilt30_left"][1]  # base y points to the left


def test_no_tilts_is_the_camera_facing_orientation_only() -> None:
    R = camera_facing_rotation(np.array([1.0, 0.0, 0.0]))  # noqa: N806
    assert [n for n, _ in tilted_orientations(R, ())] == ["camera"]
    assert [n for n, _ in tilted_orientations(R, (0.0,))] == ["camera"]
    assert TOOL_TILTS_DEG == (15.0, 30.0)


def test_leaves_crossed_counts_a_segment_through_a_leafs_box() -> None:
    scene = json.loads((EXAMPLES / "reach_occluded_fruit.json").read_text())
    geo = reconstruct(scene, camera_from_scene(scene, np.eye(4)), None)
    leaf = geo.get(2)
    assert leaf is not None and leaf.cls == "leaf"
    z = np.asarray(geo.camera.z_base)
    front, back = leaf.p_base - 0.1 * z, leaf.p_base + 0.1 * z
    assert leaves_crossed(geo, front, back) == 1
    assert leaves_crossed(geo, back, front) == 1  # either way through
    assert leaves_crossed(geo, front, back, skip=(2,)) == 0  # the leaf pushed aside
    assert leaves_crossed(geo, front, leaf.p_base - 0.01 * z) == 0  # stops short of it
    up = np.array([0.0, 0.0, 1.0])
    above = (leaf.half_height_m + 0.02) * up / np.linalg.norm(up - (up @ z) * z)
    assert leaves_crossed(geo, front + above, back + above) == 0  # passes over its box


def test_a_leaf_over_the_targets_rim_counts_with_the_radius() -> None:
    scene = json.loads((EXAMPLES / "reach_occluded_fruit.json").read_text())
    geo = reconstruct(scene, camera_from_scene(scene, np.eye(4)), None)
    leaf = geo.get(2)
    assert leaf is not None
    z = np.asarray(geo.camera.z_base)
    w = np.array([0.0, 0.0, 1.0]) - z[2] * z
    w /= np.linalg.norm(w)
    # a target just above the leaf's top edge, seen from straight in front
    target = leaf.p_base + 0.1 * z + (leaf.half_height_m + 0.01) * w
    assert leaves_crossed(geo, target - 0.3 * z, target) == 0
    assert leaves_crossed(geo, target - 0.3 * z, target, radius_m=0.03) == 1


def test_orientation_named_gives_back_what_tilted_orientations_names() -> None:
    from motion.tilt import orientation_named

    R = camera_facing_rotation(np.array([1.0, 0.0, -0.3]))  # noqa: N806
    for name, rot in tilted_orientations(R, (15.0, 30.0, 45.0)):
        assert np.allclose(orientation_named(R, name), rot)
    for bad in ("tilt", "tiltx_below", "tilt15", "tilt15_sideways", "up", "tiltnan_below"):
        with pytest.raises(ValueError, match="no tool orientation named"):
            orientation_named(R, bad)
