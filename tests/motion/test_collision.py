"""Robot vs rigid plant structures: hand-built collision on/off cases."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from motion.camera import D435I_1280X720, Camera
from motion.collision import CollisionWorld, Obstacle, arm_of_shape, obstacles_from_scene
from motion.embedded import embedded_urdf
from motion.robot import build_robot
from motion.scene3d import reconstruct

pin = pytest.importorskip("pinocchio")
RBY1 = Path(__file__).resolve().parents[3] / "shared" / "robots" / "rby1a" / "model.urdf"
MODELS = ["embedded", pytest.param("rby1a", marks=pytest.mark.skipif(
    not RBY1.is_file(), reason="../shared RB-Y1 URDF absent"))]


@pytest.fixture(scope="module", params=MODELS)
def robot(request: pytest.FixtureRequest):  # noqa: ANN201
    text = embedded_urdf() if request.param == "embedded" else RBY1.read_text()
    return build_robot(text, request.param)


def tcp(robot, side: str) -> np.ndarray:  # noqa: ANN001
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.asarray(robot.q_home))
    return np.array(data.oMf[robot.arm(side).tcp_frame].translation)


def sphere(oid: int, centre: np.ndarray, radius: float) -> Obstacle:
    return Obstacle(oid, "fruit", "sphere", np.array([centre, centre]), radius)


def test_sphere_at_the_tool_collides_and_names_the_object(robot) -> None:  # noqa: ANN001
    p = tcp(robot, "right")
    checker = CollisionWorld(robot, [sphere(9, p, 0.03)]).checker()
    assert not checker.is_free(robot.q_home)
    contact = checker.contacts(robot.q_home)[0]
    assert contact.object_id == 9 and contact.other == "fruit 9"
    assert arm_of_shape(contact.robot_shape) == "right"


def test_far_sphere_and_empty_world_are_free(robot) -> None:  # noqa: ANN001
    far = CollisionWorld(robot, [sphere(9, np.array([2.0, 0.0, 1.0]), 0.05)]).checker()
    assert far.is_free(robot.q_home) and far.contacts(robot.q_home) == ()
    assert CollisionWorld(robot).checker().is_free(robot.q_home)


def test_allowed_contact_is_ignored_for_that_arm_only(robot) -> None:  # noqa: ANN001
    p = tcp(robot, "right")
    world = CollisionWorld(robot, [sphere(9, p, 0.03)])
    assert world.checker({("right", 9)}).is_free(robot.q_home)
    assert not world.checker({("left", 9)}).is_free(robot.q_home)


def test_capsule_obstacle_across_the_tool_collides(robot) -> None:  # noqa: ANN001
    p = tcp(robot, "left")
    seg = np.array([p + [0, 0, -0.2], p + [0, 0, 0.2]])
    stem = Obstacle(3, "stem", "capsule", seg, 0.01)
    checker = CollisionWorld(robot, [stem]).checker()
    assert not checker.is_free(robot.q_home)
    assert checker.contacts(robot.q_home)[0].other == "stem 3"


def test_margin_inflates_only_rigid_objects() -> None:
    cam = Camera(D435I_1280X720, np.eye(4))
    scene = {"objects": [
        {"id": 1, "class": "fruit", "bbox": [600, 320, 680, 400], "depth": 0.5},
        {"id": 2, "class": "leaf", "bbox": [500, 300, 700, 420], "depth": 0.45},
        {"id": 3, "class": "stem", "bbox": [630, 0, 650, 300], "depth": 0.55}]}
    geo = reconstruct(scene, cam)
    obstacles = obstacles_from_scene(geo, margin_m=0.02)
    assert [o.object_id for o in obstacles] == [1, 3]  # the leaf is pushable, not an obstacle
    fruit = obstacles[0]
    assert fruit.kind == "sphere" and fruit.radius_m == pytest.approx(
        40 * 0.5 / 915.0 + 0.02)
    assert obstacles[1].kind == "capsule"


def test_a_leaf_box_blocks_only_a_checker_that_names_it(robot) -> None:  # noqa: ANN001
    p = tcp(robot, "right")
    leaf = Obstacle(7, "leaf", "box", np.array([p, p]), 0.01, (0.05, 0.08, 0.01),
                    np.eye(3), True)
    world = CollisionWorld(robot, [leaf])
    assert world.flexible_ids == {7}
    q = np.asarray(robot.q_home)
    assert world.checker().is_free(q)  # leaves are pushable: not obstacles by default
    blocking = world.checker(blocking=(7,))
    assert not blocking.is_free(q)
    assert blocking.contacts(q)[0].object_id == 7


def test_the_two_arms_keep_a_margin_from_each_other_and_nothing_else_does(robot) -> None:  # noqa: ANN001
    """Cross-arm pairs carry ARM_ARM_MARGIN_M (the simulator counts any arm-arm contact as a
    safety risk); arm-torso pairs and obstacle pairs have none of their own."""
    from motion.collision import ARM_ARM_MARGIN_M

    c = CollisionWorld(robot, [Obstacle(1, "fruit", "sphere", np.zeros((2, 3)), 0.05)]).checker()
    margins = {(a, b): c._gdata.collisionRequests[k].security_margin
               for k, (a, b, _) in enumerate(c.world._pairs)}
    cross = [m for (a, b), m in margins.items() if {arm_of_shape(a), arm_of_shape(b)} == {"right", "left"}]
    assert cross and all(m == ARM_ARM_MARGIN_M for m in cross)
    others = [m for (a, b), m in margins.items() if {arm_of_shape(a), arm_of_shape(b)} != {"right", "left"}]
    assert others and all(m == 0.0 for m in others)
    assert ARM_ARM_MARGIN_M == 0.01
