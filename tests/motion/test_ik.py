"""IK (Eq. 29): against forward kinematics, limits, unreachable goals, determinism."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from motion.embedded import embedded_urdf
from motion.errors import IKFailure
from motion.ik import IKConfig, build_ik, solve_ik
from motion.primitives import Pose
from motion.robot import build_robot

pin = pytest.importorskip("pinocchio")
RBY1 = Path(__file__).resolve().parents[3] / "shared" / "robots" / "rby1a" / "model.urdf"
MODELS = ["embedded", pytest.param("rby1a", marks=pytest.mark.skipif(
    not RBY1.is_file(), reason="../shared RB-Y1 URDF absent"))]


@pytest.fixture(scope="module", params=MODELS)
def robot(request: pytest.FixtureRequest):  # noqa: ANN201
    text = embedded_urdf() if request.param == "embedded" else RBY1.read_text()
    return build_robot(text, request.param)


def fk(robot, q: np.ndarray, side: str) -> Pose:  # noqa: ANN001
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.asarray(q))
    m = data.oMf[robot.arm(side).tcp_frame]
    return Pose(m.rotation, m.translation)


@pytest.mark.parametrize("side", ["right", "left"])
def test_solutions_reproduce_forward_kinematics_within_limits(robot, side: str) -> None:  # noqa: ANN001
    rng = np.random.default_rng(11)
    sl = robot.arm(side).q_slice
    lo, hi = np.asarray(robot.lower_rad)[sl], np.asarray(robot.upper_rad)[sl]
    for _ in range(6):
        q_true = np.array(robot.q_home)
        # Goals from FK of configurations near home: reachable by construction.
        q_true[sl] = np.clip(q_true[sl] + rng.uniform(-0.6, 0.6, 7), lo, hi)
        goal = fk(robot, q_true, side)
        sol = solve_ik(robot, build_ik(side, goal, robot.q_home, seed=1))
        got = fk(robot, sol.q, side)
        assert np.linalg.norm(got.p - goal.p) < 1e-3
        assert np.linalg.norm(pin.log3(got.R.T @ goal.R)) < 1e-2
        assert np.all(sol.q[sl] >= lo - 1e-12) and np.all(sol.q[sl] <= hi + 1e-12)
        other = robot.arm("left" if side == "right" else "right").q_slice
        assert np.array_equal(sol.q[other], np.asarray(robot.q_home)[other])


def test_far_goal_is_unreachable(robot) -> None:  # noqa: ANN001
    goal = Pose(np.eye(3), [2.0, -0.2, 1.2])
    with pytest.raises(IKFailure) as info:
        solve_ik(robot, build_ik("right", goal, robot.q_home, config=IKConfig(restarts=2)))
    assert info.value.reason == "unreachable" and info.value.position_error_m > 0.5


def test_goal_beyond_a_narrowed_limit_reports_joint_limits() -> None:
    # Narrow right_arm_3 (elbow) to [-0.3, 0.0175]: a goal that needs a bent elbow fails.
    text = embedded_urdf().replace('name="right_arm_3" type="revolute"', 'name="right_arm_3" '
                                   'type="revolute"', 1)
    text = text.replace('<limit effort="100" velocity="3.14" lower="-2.618" upper="0.01745"/>',
                        '<limit effort="100" velocity="3.14" lower="-0.3" upper="0.01745"/>', 1)
    robot = build_robot(text, "narrowed")
    q = np.array(robot.q_home)
    q[7:14] = [0.0, -0.2, 0.0, -1.8, 0.0, 0.5, 0.0]  # FK taken outside the narrowed limit
    goal = fk(robot, q, "right")
    with pytest.raises(IKFailure) as info:
        solve_ik(robot, build_ik("right", goal, np.zeros(14), config=IKConfig(restarts=3)))
    assert info.value.reason == "joint_limits"
    assert [lv.joint for lv in info.value.limits] == ["right_arm_3"]
    assert info.value.limits[0].lower_rad == pytest.approx(-0.3)


def test_rejecting_every_solution_reports_rejected(robot) -> None:  # noqa: ANN001
    goal = fk(robot, robot.q_home, "right")
    with pytest.raises(IKFailure) as info:
        solve_ik(robot, build_ik("right", goal, robot.q_home, config=IKConfig(restarts=1)),
                 accept=lambda q: False)
    assert info.value.reason == "rejected" and info.value.q_rejected is not None


def test_same_seed_same_solution(robot) -> None:  # noqa: ANN001
    q = np.array(robot.q_home)
    q[7:14] += [0.3, -0.2, 0.3, 0.3, 0.3, 0.2, 0.3]
    goal = fk(robot, q, "right")
    seed_q = np.zeros(14)  # far from the goal: restarts matter
    a = solve_ik(robot, build_ik("right", goal, seed_q, seed=5))
    b = solve_ik(robot, build_ik("right", goal, seed_q, seed=5))
    assert np.array_equal(a.q, b.q) and a.attempt == b.attempt
