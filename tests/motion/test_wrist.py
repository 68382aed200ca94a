"""Wrist and tool radii read off an arm's collision shapes (motion/wrist.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest.importorskip("pinocchio")

from motion.embedded import embedded_urdf  # noqa: E402
from motion.push import edge_clearance_m, hold_clearance_m  # noqa: E402
from motion.robot import build_robot  # noqa: E402
from motion.wrist import DEFAULT_TOOL_RADIUS_M, tool_radius_m, wrist_radius_m  # noqa: E402

RBY1 = Path(__file__).resolve().parents[3] / "shared" / "robots" / "rby1a" / "model.urdf"


def test_embedded_tool_is_the_gripper_capsule_and_the_wrist_is_the_wider_link() -> None:
    robot = build_robot(embedded_urdf(), "embedded")
    for side in ("left", "right"):
        assert tool_radius_m(robot, side) == pytest.approx(0.04)  # link_*_arm_6 capsule
        assert wrist_radius_m(robot, side) == pytest.approx(0.045)  # link_*_arm_5
        # the embedded arm keeps the clearing push's constants of before
        assert edge_clearance_m(robot, side) == pytest.approx(0.045)
        assert hold_clearance_m(robot, side) == pytest.approx(0.11)


@pytest.mark.skipif(not RBY1.is_file(), reason="../shared RB-Y1 URDF absent")
def test_rby1_wrist_capsule_contains_the_tcp_so_it_is_the_tool() -> None:
    robot = build_robot(RBY1.read_text(), "rby1a")
    for side in ("left", "right"):
        assert tool_radius_m(robot, side) == pytest.approx(0.075)
        assert wrist_radius_m(robot, side) == pytest.approx(0.075)
        assert edge_clearance_m(robot, side) == pytest.approx(0.08)
        assert hold_clearance_m(robot, side) == pytest.approx(0.17)


def test_default_tool_radius_is_the_embedded_gripper() -> None:
    assert pytest.approx(0.04) == DEFAULT_TOOL_RADIUS_M
