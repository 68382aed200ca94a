"""OMPL planning: detours around obstacles, dense re-checks, seeds, time bounds, push lines."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from motion.collision import CollisionWorld, Obstacle
from motion.embedded import embedded_urdf
from motion.errors import PlanningFailure
from motion.planning import (
    PlanningConfig,
    cartesian_segment,
    densify,
    first_collision,
    path_length,
    plan_joint_path,
)
from motion.primitives import Pose, straight_segment
from motion.robot import build_robot

pin = pytest.importorskip("pinocchio")
pytest.importorskip("ompl")
RBY1 = Path(__file__).resolve().parents[3] / "shared" / "robots" / "rby1a" / "model.urdf"
MODELS = ["embedded", pytest.param("rby1a", marks=pytest.mark.skipif(
    not RBY1.is_file(), reason="../shared RB-Y1 URDF absent"))]
GOAL_RIGHT = np.array([-0.9, -0.3, 0.4, -1.2, 0.2, 0.8, 0.0])


@pytest.fixture(scope="module", params=MODELS)
def robot(request: pytest.FixtureRequest):  # noqa: ANN201
    text = embedded_urdf() if request.param == "embedded" else RBY1.read_text()
    return build_robot(text, request.param)


def tcp_at(robot, q: np.ndarray) -> np.ndarray:  # noqa: ANN001
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    return np.array(data.oMf[robot.arm("right").tcp_frame].translation)


def blocked_world(robot):  # noqa: ANN001, ANN201
    """A sphere on the straight joint path's midpoint, clear of start and goal."""
    q_goal = np.array(robot.q_home)
    q_goal[7:14] = GOAL_RIGHT
    mid = 0.5 * (np.asarray(robot.q_home) + q_goal)
    ball = Obstacle(5, "fruit", "sphere", np.array([tcp_at(robot, mid)] * 2), 0.05)
    world = CollisionWorld(robot, [ball])
    return world, q_goal


def test_densify_bounds_every_joint_step() -> None:
    wp = np.array([[0.0] * 7, [0.5] + [0.0] * 6, [0.5, 0.3] + [0.0] * 5])
    dense = densify(wp, 0.01)
    assert np.max(np.abs(np.diff(dense, axis=0))) <= 0.01 + 1e-12
    assert np.allclose(dense[0], wp[0]) and np.allclose(dense[-1], wp[-1])
    assert path_length(wp) == pytest.approx(0.8)


def test_free_straight_segment_is_taken_directly(robot) -> None:  # noqa: ANN001
    q_goal = np.array(robot.q_home)
    q_goal[7:14] = GOAL_RIGHT
    path = plan_joint_path(robot, CollisionWorld(robot).checker(), "right", robot.q_home, q_goal)
    assert path.planner == "direct" and len(path.waypoints) == 2


def test_rrtconnect_detours_and_the_path_is_densely_valid(robot) -> None:  # noqa: ANN001
    world, q_goal = blocked_world(robot)
    checker = world.checker()
    assert checker.is_free(robot.q_home) and checker.is_free(q_goal)
    cfg = PlanningConfig(time_limit_s=2.0)
    path = plan_joint_path(robot, checker, "right", robot.q_home, q_goal, seed=3, config=cfg)
    assert path.planner == "RRTConnect" and len(path.waypoints) >= 3
    assert np.allclose(path.waypoints[0], np.asarray(robot.q_home)[7:14])
    assert np.allclose(path.waypoints[-1], GOAL_RIGHT)
    dense = densify(path.waypoints, 0.005)  # finer than the planner's own re-check
    assert first_collision(checker, robot.q_home, slice(7, 14), dense) is None
    lo, hi = np.asarray(robot.lower_rad)[7:14], np.asarray(robot.upper_rad)[7:14]
    assert np.all(dense >= lo - 1e-9) and np.all(dense <= hi + 1e-9)
    again = plan_joint_path(robot, world.checker(), "right", robot.q_home, q_goal, seed=3,
                            config=cfg)
    assert np.array_equal(again.waypoints, path.waypoints)  # same seed, same path


class OnlyEndpoints:
    """A validity checker under which only the start and the goal are free."""

    def __init__(self, *free: np.ndarray) -> None:
        self.free = [np.asarray(q) for q in free]

    def is_free(self, q: np.ndarray) -> bool:
        return any(np.allclose(q, f, atol=1e-9) for f in self.free)


def test_planning_is_time_bounded_and_reports_why(robot) -> None:  # noqa: ANN001
    q_goal = np.array(robot.q_home)
    q_goal[7:14] = GOAL_RIGHT
    checker = OnlyEndpoints(robot.q_home, q_goal)
    cfg = PlanningConfig(time_limit_s=0.2)
    with pytest.raises(PlanningFailure) as info:
        plan_joint_path(robot, checker, "right", robot.q_home, q_goal, config=cfg)  # type: ignore[arg-type]
    assert info.value.reason == "timeout" and 0.15 < info.value.time_s < 1.0
    blocked = CollisionWorld(robot, [Obstacle(1, "fruit", "sphere", np.array(
        [tcp_at(robot, np.asarray(robot.q_home))] * 2), 0.05)]).checker()
    with pytest.raises(PlanningFailure, match="start_in_collision"):
        plan_joint_path(robot, blocked, "right", robot.q_home, q_goal)


def test_cartesian_segment_follows_the_line(robot) -> None:  # noqa: ANN001
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.asarray(robot.q_home))
    m = data.oMf[robot.arm("right").tcp_frame]
    start = Pose(m.rotation, m.translation)
    end = Pose(m.rotation, m.translation + [0.0, -0.06, 0.03])
    poses = straight_segment(start, end, 0.01)
    seg = cartesian_segment(robot, CollisionWorld(robot).checker(), "right", robot.q_home, poses)
    assert len(seg.waypoints) == len(poses) and seg.length_m == pytest.approx(np.sqrt(0.0045))
    q = np.array(robot.q_home)
    for qa, pose in zip(seg.waypoints, poses, strict=True):
        q[7:14] = qa
        assert np.linalg.norm(tcp_at(robot, q) - pose.p) < 1e-3
    wall = Obstacle(2, "stem", "capsule", np.array([end.p + [0, 0, -0.2], end.p + [0, 0, 0.2]]),
                    0.02)
    with pytest.raises(PlanningFailure) as info:
        cartesian_segment(robot, CollisionWorld(robot, [wall]).checker(), "right",
                          robot.q_home, poses)
    assert info.value.reason == "collision" and info.value.q_blocked is not None
