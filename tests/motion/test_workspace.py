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
