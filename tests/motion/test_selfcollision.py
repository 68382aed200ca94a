"""The derived disabled-collision-pair list."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from motion.embedded import embedded_urdf
from motion.robot import build_robot

pin = pytest.importorskip("pinocchio")
RBY1 = Path(__file__).resolve().parents[3] / "shared" / "robots" / "rby1a" / "model.urdf"


def _pairs(robot) -> dict[tuple[str, str], str]:  # noqa: ANN001
    return {(d.first, d.second): d.reason for d in robot.disabled_pairs}


def test_embedded_pairs_are_rigid_or_adjacent() -> None:
    robot = build_robot(embedded_urdf(), "embedded")
    pairs = _pairs(robot)
    assert pairs[("link_torso_1/0", "link_torso_2/0")] == "rigid"
    assert pairs[("link_right_arm_5/0", "link_right_arm_6/0")] == "adjacent"
    # link_right_arm_1 has no geometric parent but link_torso_5 (arm_0 has no capsule).
    assert pairs[("link_torso_5/0", "link_right_arm_1/0")] == "adjacent"
    assert ("link_right_arm_1/0", "link_left_arm_1/0") not in pairs
    assert set(pairs.values()) <= {"rigid", "adjacent", "neutral"}


@pytest.mark.skipif(not RBY1.is_file(), reason="../shared RB-Y1 URDF absent")
def test_rby1_neutral_overlaps_are_disabled_and_documented() -> None:
    robot = build_robot(RBY1.read_text(), "rby1a")
    pairs = _pairs(robot)
    # Non-adjacent capsules that already overlap at the neutral pose (elbow / wrist).
    for side in ("right", "left"):
        assert pairs[(f"link_{side}_arm_3/0", f"link_{side}_arm_5/0")] == "neutral"
    assert sum(r == "neutral" for r in pairs.values()) == 2
    assert sum(r == "adjacent" for r in pairs.values()) == 12


def test_active_pairs_are_free_at_neutral_and_collide_when_arms_cross() -> None:
    for text in [embedded_urdf()] + ([RBY1.read_text()] if RBY1.is_file() else []):
        robot = build_robot(text, "x")
        data, gdata = robot.model.createData(), pin.GeometryData(robot.geom_model)
        q = pin.neutral(robot.model)
        assert not pin.computeCollisions(robot.model, data, robot.geom_model, gdata, q, False)
        names = {(robot.geom_model.geometryObjects[p.first].name,
                  robot.geom_model.geometryObjects[p.second].name)
                 for p in robot.geom_model.collisionPairs}
        assert not names & set(_pairs(robot))
        # Swing both forearms inward across the chest: the arms must collide.
        crossed = np.array(q)
        crossed[[0, 3]] = [-1.5, -1.6]   # left arm_0 forward, elbow bent
        crossed[[7, 10]] = [-1.5, -1.6]
        crossed[[2, 9]] = [-1.2, 1.2]
        hit = pin.computeCollisions(robot.model, data, robot.geom_model, gdata, crossed, False)
        assert hit
