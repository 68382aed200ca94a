"""Robot model resolution, loading and the reduced arms-only model."""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest

from motion.embedded import embedded_urdf
from motion.errors import RobotModelError
from motion.robot import ENV_VAR, RobotConfig, build_robot, load_robot

pin = pytest.importorskip("pinocchio")
RBY1 = Path(__file__).resolve().parents[3] / "shared" / "robots" / "rby1a" / "model.urdf"
MODELS = ["embedded", pytest.param("rby1a", marks=pytest.mark.skipif(
    not RBY1.is_file(), reason="../shared RB-Y1 URDF absent"))]


@pytest.fixture(scope="module", params=MODELS)
def robot(request: pytest.FixtureRequest):  # noqa: ANN201
    if request.param == "embedded":
        return build_robot(embedded_urdf(), "embedded")
    return build_robot(RBY1.read_text(), f"--robot {RBY1}")


def test_reduced_model_has_two_seven_dof_arms(robot) -> None:  # noqa: ANN001
    assert robot.model.nq == 14
    left, right = robot.arm("left"), robot.arm("right")
    assert (left.q_start, right.q_start) == (0, 7)
    assert right.joint_names[0] == "right_arm_0" and 0.7 < right.reach_m < 0.9
    assert not robot.q_home.flags.writeable


def test_home_pose_is_within_limits_and_collision_free(robot) -> None:  # noqa: ANN001
    q = np.asarray(robot.q_home)
    assert np.all(q >= robot.lower_rad) and np.all(q <= robot.upper_rad)
    data, gdata = robot.model.createData(), pin.GeometryData(robot.geom_model)
    assert not pin.computeCollisions(robot.model, data, robot.geom_model, gdata, q, False)


def test_head_camera_pose_looks_forward_and_down(robot) -> None:  # noqa: ANN001
    t = np.asarray(robot.T_base_head_camera)
    assert np.allclose(t[:3, :3].T @ t[:3, :3], np.eye(3))
    z = t[:3, 2]
    assert z[0] > 0.7 and z[2] < -0.4  # head_1 = 0.6 rad tilt
    assert 1.3 < t[2, 3] < 1.6


def test_tcp_z_axis_is_the_gripper_pointing_direction(robot) -> None:  # noqa: ANN001
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, pin.neutral(robot.model))
    for side in ("left", "right"):
        tcp = data.oMf[robot.arm(side).tcp_frame]
        ee = data.oMf[robot.model.getFrameId(f"ee_{side}")]
        assert np.allclose(tcp.rotation[:, 2], [0, 0, -1], atol=1e-9)  # arms hang down
        assert np.isclose(ee.translation[2] - tcp.translation[2], 0.10)


def test_resolution_order_explicit_then_env_then_embedded(monkeypatch: pytest.MonkeyPatch,
                                                          tmp_path: Path) -> None:
    monkeypatch.delenv(ENV_VAR, raising=False)
    path = tmp_path / "arm.urdf"
    path.write_text(embedded_urdf())
    assert load_robot(path).source == f"--robot {path}"
    monkeypatch.setenv(ENV_VAR, str(path))
    env = load_robot()
    assert env.source == f"${ENV_VAR} {path}" and env.resolution[0] == "--robot: not given"
    monkeypatch.delenv(ENV_VAR)
    t0 = time.perf_counter()
    fallback = load_robot()
    assert fallback.source == "embedded"
    assert any(r.startswith("robot_descriptions: unavailable") for r in fallback.resolution)
    assert time.perf_counter() - t0 < 5.0  # the robot_descriptions step fails fast


def test_explicit_paths_do_not_fall_through(monkeypatch: pytest.MonkeyPatch,
                                            tmp_path: Path) -> None:
    with pytest.raises(RobotModelError, match="file not found"):
        load_robot(tmp_path / "nope.urdf")
    monkeypatch.setenv(ENV_VAR, str(tmp_path / "nope.urdf"))
    with pytest.raises(RobotModelError, match=ENV_VAR):
        load_robot()


def test_non_dual_arm_urdf_is_rejected(tmp_path: Path) -> None:
    bad = '<robot name="x"><link name="a"/><link name="b"/><joint name="j" type="revolute">' \
          '<parent link="a"/><child link="b"/><limit effort="1" velocity="1" lower="-1" ' \
          'upper="1"/></joint></robot>'
    with pytest.raises(RobotModelError, match="not an RB-Y1-like"):
        build_robot(bad, "test")
    with pytest.raises(RobotModelError) as info:
        build_robot("<robot", "test")
    assert "\n" not in info.value.one_line()


def test_config_maps_plan_arms_to_sides() -> None:
    assert RobotConfig().side_of("primary") == "right"
    assert RobotConfig(primary_side="left").side_of("secondary") == "right"
    with pytest.raises(ValueError):
        RobotConfig().side_of("third")
    with pytest.raises(ValueError):
        RobotConfig(primary_side="middle")


def test_robot_descriptions_offline_falls_through_fast(monkeypatch: pytest.MonkeyPatch,
                                                       tmp_path: Path) -> None:
    import importlib.util
    import socket

    import motion.robot as robot_mod

    monkeypatch.delenv(ENV_VAR, raising=False)
    monkeypatch.setenv("ROBOT_DESCRIPTIONS_CACHE", str(tmp_path))  # nothing cached
    real_find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: object()
                        if name == "robot_descriptions" else real_find_spec(name, *a))

    def offline(*args: object, **kwargs: object) -> None:
        raise OSError("network is unreachable")

    monkeypatch.setattr(socket, "create_connection", offline)
    t0 = time.perf_counter()
    model = robot_mod.load_robot()
    assert model.source == "embedded" and time.perf_counter() - t0 < 5.0
    assert "network is unreachable" in " ".join(model.resolution)


def test_urdfdoms_own_error_lines_become_part_of_the_one_line(tmp_path: Path) -> None:
    """urdfdom writes 'Error: ... at line N in joint.cpp' on descriptor 2 itself, before Pinocchio raises."""
    import subprocess
    import sys

    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="x"><link name="a"/><joint name="j" type="revolute"><parent link="a"/>'
                   '<child link="b"/></joint></robot>')
    root = Path(__file__).resolve().parents[2]
    res = subprocess.run([sys.executable, "-m", "agrilogic", "check", "examples/fig4_leaf_occlusion.json",
                          "examples/fig4_leaf_occlusion.plan.json", "--feasibility", "--robot", str(bad)],
                         cwd=root, capture_output=True, text=True, timeout=300)
    assert res.returncode == 2, res.stderr
    assert res.stderr.count("\n") == 1 and res.stderr.startswith("agrilogic: error: robot model"), res.stderr
    assert "(urdfdom: Joint [j] is of type REVOLUTE but it does not specify limits)" in res.stderr
