"""Execution with the real robot model: URDF in MuJoCo, the feasibility gate, tracking."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from hand_canopy import hand_scene  # registered by tests/conftest.py

from agrilogic.errors import InputError
from agrilogic.plan import Action, Plan
from agrilogic.sim.bundle import build_scene, scene_from_canopy
from agrilogic.sim.executable import look_scene
from agrilogic.sim.execute import ExecConfig, execute_plan
from agrilogic.sim.rig import HEAD_T_BASE_CAMERA, T_BASE_CAMERA
from agrilogic.sim.track import along_line, stop_at_waypoints

pytest.importorskip("pinocchio")
pytest.importorskip("ompl")

from agrilogic.sim.robot_plan import Arms, load_arms  # noqa: E402

RBY1 = Path(__file__).resolve().parents[3] / "shared" / "robots" / "rby1a" / "model.urdf"
# A generated scene whose literal cooperative plan (push the leaf with the secondary arm,
# approach the fruit with the primary) the gate accepts at 320x180 (variant 0), and whose leaf
# blocks the approach alone (the cooperative label, asp/reference.lp).
SEED, SCENARIO = 2, "ripe_leaf_occluded"


@pytest.fixture(scope="module")
def arms() -> Arms:
    return load_arms(None, seed=0)


def _ids(graph: dict) -> dict[int, int]:
    return {o["sim_part"]: o["id"] for o in graph["objects"]}


def _cooperative_plan(labels: dict) -> dict:
    return {"task": "harvest", "target_id": labels["target_id"], "cooperation": True,
            "actions": [{"primitive": "push", "arm": "secondary",
                         "object_id": labels["flexible_occluders"][0], "displacement": 0.08},
                        {"primitive": "approach", "arm": "primary",
                         "object_id": labels["target_id"]}]}


def _tcp_match(arms_: Arms, model: object, data: object, q14: np.ndarray) -> float:
    import pinocchio as pin

    robot = arms_.gate.robot
    for arm in robot.arms:
        for i, name in enumerate(arm.joint_names):
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            data.qpos[model.jnt_qposadr[j]] = q14[arm.q_start + i]
    mujoco.mj_forward(model, data)
    pd = robot.model.createData()
    pin.framesForwardKinematics(robot.model, pd, q14)
    err = 0.0
    for arm in robot.arms:
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"tcp_{arm.side}")
        tcp = pd.oMf[arm.tcp_frame]
        err = max(err, float(np.abs(data.site_xpos[site] - tcp.translation).max()),
                  float(np.abs(data.site_xmat[site].reshape(3, 3) - tcp.rotation).max()))
    return err


def _check_kinematics(arms_: Arms) -> None:
    sim = scene_from_canopy(hand_scene("none"), 64, 36, arms="robot", robot=arms_.mjcf)
    try:
        model = sim.compiled.model
        assert model.nu == 14 and all(model.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT)
        capsules = [g for g in range(model.ngeom)
                    if (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "")
                    .startswith("robot_") and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE]
        assert len(capsules) == len(arms_.gate.robot.geom_model.geometryObjects)
        rng = np.random.default_rng(0)
        home = np.asarray(arms_.gate.robot.q_home)
        for _ in range(3):  # MuJoCo's TCP site = the gate's TCP frame
            assert _tcp_match(arms_, model, sim.data, home + rng.uniform(-0.5, 0.5, 14)) < 1e-5
    finally:
        sim.close()


def test_embedded_robot_in_mujoco_has_the_gates_kinematics(arms: Arms) -> None:
    assert arms.gate.robot.source == "embedded"
    _check_kinematics(arms)


def test_a_torso_posture_reaches_the_gate_and_the_mujoco_body(arms: Arms) -> None:
    """``load_arms(config=...)``: the gate holds the torso there and MuJoCo locks it there too,
    so the TCPs still agree; the shoulders are lower than upright (benchmarks/reference_whatif.py)."""
    from motion.gate_config import MotionGateConfig
    from motion.robot import RobotConfig

    squat = (0.0, 0.54, -1.08, 0.54, 0.0, 0.0)
    low = load_arms(None, 0, MotionGateConfig(robot=RobotConfig(torso_rad=squat)))
    assert low.gate.robot.config.torso_rad == squat
    _check_kinematics(low)
    import pinocchio as pin

    def shoulder_z(a: Arms) -> float:
        robot = a.gate.robot
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, np.asarray(robot.q_home))
        return float(data.oMf[robot.model.getFrameId("link_torso_5")].translation[2])

    assert shoulder_z(low) < shoulder_z(arms) - 0.05  # 0.10 m lower for this posture


@pytest.mark.skipif(not RBY1.is_file(), reason="RB-Y1 URDF not present (../shared)")
def test_rby1_urdf_in_mujoco_has_the_gates_kinematics() -> None:
    _check_kinematics(load_arms(RBY1))


def test_robot_stands_at_the_camera_base_frame_and_is_hidden_from_observations(
        arms: Arms) -> None:
    sim = scene_from_canopy(hand_scene("leaf"), 96, 54, arms="robot", robot=arms.mjcf)
    proxy = scene_from_canopy(hand_scene("leaf"), 96, 54)
    try:
        t = np.asarray(sim.graph["camera"]["T_base_camera"])
        base = mujoco.mj_name2id(sim.compiled.model, mujoco.mjtObj.mjOBJ_BODY, "base")
        assert np.allclose(sim.data.xpos[base], 0) and np.allclose(sim.data.xmat[base],
                                                                   np.eye(3).ravel())
        # the observation (and so the ground truth) does not see the robot ...
        assert np.array_equal(sim.obs.rgb, proxy.obs.rgb)
        assert np.array_equal(sim.obs.depth_m, proxy.obs.depth_m)
        assert sim.graph["relations"] == proxy.graph["relations"]
        # ... the third-person view for GIFs does
        view, pview = sim.renderer.overview(sim.data, 96, 64), proxy.renderer.overview(
            proxy.data, 96, 64)
        assert np.abs(view.astype(int) - pview.astype(int)).sum(axis=-1).astype(bool).mean() > 0.1
    finally:
        sim.close()
        proxy.close()
    assert np.allclose(t, T_BASE_CAMERA, atol=1e-6)
    # the head camera pose the rig module computes is motion.robot's default
    assert np.allclose(HEAD_T_BASE_CAMERA, arms.gate.robot.T_base_head_camera, atol=1e-9)


def test_trajectories_respect_the_velocity_bound() -> None:
    wp = np.array([[0.0] * 7, [1.0, -0.5, 0, 0, 0, 0, 0.2], [1.2, 0.3, 0, 0, 0, 0, 0.0]])
    traj = stop_at_waypoints(wp, v_max=0.8, a_max=3.0)
    ts = np.linspace(0, traj.duration_s, 2000)
    vel = np.array([traj.sample(t)[1] for t in ts])
    assert np.abs(vel).max() <= 0.8 + 1e-9
    assert np.allclose(traj.sample(traj.duration_s)[0], wp[-1])
    line = along_line(np.linspace(0, 0.3, 11)[:, None] * np.ones(7), 0.10, 0.1, 0.8, 3.0)
    assert line.duration_s == pytest.approx(1.5)  # 1.5 * length / v_line


def test_verified_plan_executes_with_the_robot_and_is_deterministic(arms: Arms) -> None:
    outs, finals = [], []
    for _ in range(2):
        sim = build_scene(SEED, SCENARIO, 320, 180, arms="robot", robot=arms.mjcf)
        try:
            plan = _cooperative_plan(sim.labels)
            outs.append(execute_plan(sim, Plan.from_json(plan), ExecConfig(), gate=arms.gate))
            finals.append(np.asarray(sim.data.qpos).copy())
        finally:
            sim.close()
    out = outs[0]
    assert out.mode == "robot" and "embedded" in (out.robot or "")
    assert out.outcome == "success_safe", out.to_json()
    assert [a.primitive for a in out.actions] == ["push", "approach"]
    assert all(a.reached and a.error_m < 0.005 for a in out.actions)
    assert out.actions[0].line_deviation_m is not None and out.actions[0].line_deviation_m < 0.01
    assert out.visible_fraction_after > out.visible_fraction_before
    assert 2.0 < out.time_s < 20.0  # simulated seconds
    a, b = (dict(o.to_json(), screening_ms=None) for o in outs)
    assert a == b and np.array_equal(finals[0], finals[1])


def test_plan_the_gate_rejects_aborts_with_reason_infeasible(arms: Arms) -> None:
    sim = scene_from_canopy(hand_scene("leaf"), 160, 90, arms="robot", robot=arms.mjcf)
    ids = _ids(sim.graph)
    plan = Plan("harvest", ids[3], True, (Action("push", "secondary", ids[1], 0.08),
                                          Action("approach", "primary", ids[3])))
    try:
        out = execute_plan(sim, plan, gate=arms.gate)  # pushing the (rigid) stem
    finally:
        sim.close()
    assert out.aborted and out.outcome == "abort" and out.abort_code == "infeasible"
    assert out.abort_reasons[0].startswith("infeasible: collision_rigid")
    assert "collision_rigid" in out.feasibility and out.time_s == 0.0


def test_missing_or_broken_robot_model_is_an_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="file not found") as exc:
        load_arms(tmp_path / "nope.urdf")
    assert "\n" not in exc.value.one_line()
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='base'/>")
    with pytest.raises(InputError):
        load_arms(broken)
    armless = tmp_path / "armless.urdf"
    armless.write_text("<robot name='x'><link name='base'/></robot>")
    with pytest.raises(InputError, match="RB-Y1-like"):
        load_arms(armless)


def test_robot_arms_without_a_gate_is_an_input_error(arms: Arms) -> None:
    sim = scene_from_canopy(hand_scene("none"), 64, 36, arms="robot", robot=arms.mjcf)
    try:
        with pytest.raises(InputError, match="gate"):
            execute_plan(sim, Plan("idle", None, False, ()))
    finally:
        sim.close()


def test_a_tilted_approach_executes_where_the_camera_facing_one_is_blocked(arms: Arms) -> None:
    """dense_unripe seed 9 (the 100-trial campaign's t0009): the rule baseline's approach on
    fruit 27 meets fruit 31 with the camera-facing tool; the gate keeps a tilted tool, and the
    arm reaches that pose (position and orientation) in MuJoCo."""
    import dataclasses

    sim = build_scene(9, "dense_unripe", 320, 180, 0, arms="robot", robot=arms.mjcf)
    try:
        plan = Plan("thin", 27, False, (Action("approach", "primary", 27),))
        paper = dataclasses.replace(arms.gate, config=dataclasses.replace(
            arms.gate.config, tool_tilts_deg=(), mirror_roles=False))
        blocked = paper.screen_plan(plan, look_scene(sim.graph))
        assert [v.code for v in blocked.violations if v.is_error] == ["collision_rigid"]
        report = arms.gate.screen_plan(plan, look_scene(sim.graph))
        assert report.feasible and report.actions[0].orientation is not None
        assert report.actions[0].orientation.startswith("tilt")
        out = execute_plan(sim, plan, ExecConfig(), gate=arms.gate)
    finally:
        sim.close()
    a = out.actions[0]
    assert not out.aborted
    assert a.reached and a.error_m < 0.005
    assert a.rotation_error_rad is not None and a.rotation_error_rad < 0.02
    assert a.orientation == report.actions[0].orientation and a.side == "right"
