"""The arm workspace centre (motion/workspace.py) on the embedded model: mirrored arms have
mirrored centres, in front of their own shoulder and within reach."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pinocchio")

from motion.primitives import camera_facing_rotation  # noqa: E402
from motion.robot import load_robot  # noqa: E402
from motion.workspace import GRID_X_M, GRID_Y_M, GRID_Z_M, reachable_grid, workspace_centre  # noqa: E402


def test_embedded_centres_are_mirrored_in_front_of_each_shoulder(tmp_path) -> None:  # noqa: ANN001
    from motion.embedded import embedded_urdf

    path = tmp_path / "embedded.urdf"
    path.write_text(embedded_urdf())
    robot = load_robot(path)
    rot = camera_facing_rotation(np.array([1.0, 0.0, 0.0]))
    right, left = (workspace_centre(robot, s, rot) for s in ("right", "left"))
    assert right[1] < -0.1 and left[1] > 0.1  # each arm's centre on its own side
    assert np.allclose(right * [1, -1, 1], left, atol=0.02)  # the arms are mirror images
    grid = reachable_grid(robot, "right", rot)
    assert 0 < len(grid) < len(GRID_X_M) * len(GRID_Y_M) * len(GRID_Z_M)
    assert min(GRID_X_M) <= right[0] <= max(GRID_X_M)
    assert min(GRID_Z_M) <= right[2] <= max(GRID_Z_M)


def test_reach_map_is_the_grid_the_centre_is_taken_from(tmp_path) -> None:  # noqa: ANN001
    """``reach_map`` on the fixed grid marks exactly the points ``reachable_grid`` returns,
    and a point far out of reach (2 m ahead) is never marked."""
    from motion.embedded import embedded_urdf
    from motion.workspace import reach_map

    path = tmp_path / "embedded.urdf"
    path.write_text(embedded_urdf())
    robot = load_robot(path)
    rot = camera_facing_rotation(np.array([1.0, 0.0, 0.0]))
    hit = reach_map(robot, "left", rot, GRID_X_M, GRID_Y_M, GRID_Z_M)
    assert hit.shape == (len(GRID_Z_M), len(GRID_X_M), len(GRID_Y_M))
    marked = {(x, y, z) for k, z in enumerate(GRID_Z_M) for i, x in enumerate(GRID_X_M)
              for j, y in enumerate(GRID_Y_M) if hit[k, i, j]}
    assert marked == {tuple(p) for p in reachable_grid(robot, "left", rot).tolist()}
    far = reach_map(robot, "left", rot, (2.0,), (0.0, 0.3), (1.1,))
    assert not far.any()
