"""The feasibility gate on the example scenes, both robot models, and broken inputs."""

from __future__ import annotations

import copy
import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from agrilogic.errors import InputError
from agrilogic.ontology import Ontology
from agrilogic.plan import Plan
from agrilogic.scene import Scene, scene_from_json
from agrilogic.violation import Violation
from motion.errors import CameraError
from motion.feasibility import SCREENED_PRIMITIVES, FeasibilityGate, FeasibilityReport

pytest.importorskip("pinocchio")
pytest.importorskip("ompl")
ROOT = Path(__file__).resolve().parents[2]
RBY1 = ROOT.parent / "shared" / "robots" / "rby1a" / "model.urdf"
EXAMPLES = ROOT / "examples"
MODELS = ["embedded", pytest.param("rby1a", marks=pytest.mark.skipif(
    not RBY1.is_file(), reason="../shared RB-Y1 URDF absent"))]


def typed(plan: dict[str, Any], scene: dict[str, Any]) -> tuple[Plan, Scene]:
    """A plan and a scene document as the gate takes them: a typed Plan and an admitted Scene."""
    return Plan.from_json({"cooperation": False, **plan}), scene_from_json(scene)


def load(name: str) -> tuple[dict[str, Any], dict[str, Any]]:
    scene = json.loads((EXAMPLES / f"{name}.json").read_text())
    plan = json.loads((EXAMPLES / f"{name}.plan.json").read_text())
    return scene, plan


@pytest.fixture(scope="module", params=MODELS)
def gate(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
         ) -> FeasibilityGate:
    if request.param == "embedded":
        from motion.embedded import embedded_urdf

        path = tmp_path_factory.mktemp("robot") / "embedded.urdf"
        path.write_text(embedded_urdf())  # explicit: immune to $AGRILOGIC_ROBOT
        return FeasibilityGate.create(robot=path, seed=0)
    return FeasibilityGate.create(robot=RBY1, seed=0)


def codes(report: FeasibilityReport) -> list[str]:
    return [v.code for v in report.violations if v.is_error]


def test_fig4_push_then_approach_is_feasible(gate: FeasibilityGate) -> None:
    scene, plan = load("reach_occluded_fruit")
    report = gate.screen_plan(*typed(plan, scene))
    assert report.feasible, report.to_text()
    push, approach = report.actions
    assert (push.side, approach.side) == ("left", "right")
    assert [g.label for g in push.goals] == ["push_precontact", "push_end"]
    # the clearing push starts beside the leaf box's edge (>= δ_pre = 0.03 m from its centre)
    # and ends α = 0.08 m beyond the centre: the segment is at least 0.11 m long
    pre, end = (np.asarray(g.goal.pose.p) for g in push.goals)
    assert push.segment is not None and push.segment.length_m >= 0.11 - 1e-9
    assert push.segment.length_m == pytest.approx(float(np.linalg.norm(end - pre)))
    assert approach.path is not None and approach.goals[0].q_arm_rad is not None


def test_unreachable_target_is_out_of_workspace(gate: FeasibilityGate) -> None:
    report = gate.screen_plan(*typed(*reversed(load("reach_unreachable"))))
    assert codes(report) == ["out_of_workspace"]
    v = report.violations[0]
    assert (v.category, v.severity, v.step, v.objects) == ("feasibility", "error", 1, (1,))
    assert "fruit 1" in v.message and "right" in v.message and "reach" in v.message
    assert v.rule.startswith("motion/")


def camera_only(gate: FeasibilityGate) -> FeasibilityGate:
    """The gate as the paper has it: the camera-facing tool orientation of Eq. (26) only."""
    return replace(gate, config=replace(gate.config, tool_tilts_deg=()))


def test_rigid_stem_blocking_names_the_stem(gate: FeasibilityGate) -> None:
    report = camera_only(gate).screen_plan(*typed(*reversed(load("reach_stem_blocked"))))
    assert codes(report) == ["collision_rigid"]
    v = report.violations[0]
    assert 2 in v.objects and "stem 2" in v.message and "step 1" in v.message
    assert dict(v.extra)["obstacle_id"] == 2
    assert report.actions[0].orientation is None  # nothing passed


def test_a_tilted_tool_reaches_the_fruit_behind_the_stem(gate: FeasibilityGate) -> None:
    """The camera-facing approach meets the stem; a tool axis tilted 15 or 30 degrees goes
    around it, and the report says which orientation was kept."""
    scene, plan = load("reach_stem_blocked")
    report = gate.screen_plan(*typed(plan, scene))
    if gate.robot.name.startswith("RBY1"):  # its 0.075-m wrist meets the stem at every tilt
        a = report.actions[0]
        assert codes(report) == ["collision_rigid"] and a.orientation is None
        assert a.orientations_tried == 9  # camera + 2 tilts x 4 sides, the camera's failure kept
        assert a.goals[0].goal.pose.R[:, 2] == pytest.approx(
            camera_only(gate).screen_plan(*typed(plan, scene)).actions[0].goals[0].goal.pose.R[:, 2])
        return
    assert report.feasible, report.to_text()
    a = report.actions[0]
    assert a.orientation is not None and a.orientation.startswith("tilt")
    assert a.orientations_tried > 1
    tilt = float(a.orientation.split("_")[0].removeprefix("tilt"))
    z_tool = a.goals[0].goal.pose.R[:, 2]
    z_cam = camera_only(gate).screen_plan(*typed(plan, scene)).actions[0].goals[0].goal.pose.R[:, 2]
    assert np.degrees(np.arccos(np.clip(z_tool @ z_cam, -1, 1))) == pytest.approx(tilt, abs=1e-6)
    assert report.to_json()["actions"][0]["orientation"] == a.orientation
    assert f"tool orientation {a.orientation}" in report.to_text()


def test_a_feasible_camera_facing_pose_is_kept_untilted(gate: FeasibilityGate) -> None:
    scene, plan = load("reach_occluded_fruit")
    plan = {**plan, "cooperation": False, "actions": plan["actions"][1:]}  # the approach alone
    assert camera_only(gate).screen_plan(*typed(plan, scene)).feasible
    report = gate.screen_plan(*typed(plan, scene))
    assert report.feasible and report.actions[0].orientation == "camera"
    assert report.actions[0].orientations_tried == 1


def test_same_seed_gives_identical_reports(gate: FeasibilityGate) -> None:
    scene, plan = load("reach_occluded_fruit")

    def stable(report: FeasibilityReport) -> dict[str, Any]:
        out = report.to_json()
        out.pop("timings_ms")
        for a in out["actions"]:
            a.pop("timings_ms")
        return out

    again = FeasibilityGate.create(robot=gate.robot.source.split(" ", 1)[1], seed=0)
    assert stable(gate.screen_plan(*typed(plan, scene))) == stable(again.screen_plan(*typed(plan, scene)))


def test_idle_plan_is_trivially_feasible(gate: FeasibilityGate) -> None:
    scene, _ = load("reach_occluded_fruit")
    report = gate.screen_plan(*typed({"task": "idle", "target_id": None, "actions": []}, scene))
    assert report.feasible and report.actions == ()


def test_bad_depth_becomes_a_step_violation(gate: FeasibilityGate) -> None:
    scene, plan = load("reach_occluded_fruit")
    for bad in (None, 0.0, float("nan")):
        broken = copy.deepcopy(scene)
        broken["objects"][0]["depth"] = bad
        report = gate.screen_plan(*typed(plan, broken))
        assert "bad_depth" in codes(report)
        v = next(v for v in report.violations if v.code == "bad_depth")
        assert v.objects == (1,) and "fruit 1" in v.message


def test_unplaced_rigid_object_not_in_the_plan_is_a_warning(gate: FeasibilityGate) -> None:
    scene, plan = load("reach_occluded_fruit")
    broken = copy.deepcopy(scene)
    del broken["objects"][2]["depth"]  # stem 3
    report = gate.screen_plan(*typed(plan, broken))
    assert report.feasible
    assert [(v.severity, v.code, v.objects) for v in report.violations] == [
        ("warning", "bad_depth", (3,))]


def test_missing_camera_uses_the_head_link(gate: FeasibilityGate) -> None:
    scene, plan = load("reach_occluded_fruit")
    del scene["camera"]
    report = gate.screen_plan(*typed(plan, scene))
    assert report.camera_source == "head_link" and report.feasible


def test_malformed_camera_raises_and_the_callback_reports_it(gate: FeasibilityGate) -> None:
    scene, plan = load("reach_occluded_fruit")
    scene["camera"]["T_base_camera"] = [[1, 0, 0]]
    with pytest.raises(CameraError) as info:
        gate.screen_plan(*typed(plan, scene))
    assert isinstance(info.value, InputError) and "\n" not in info.value.one_line()
    violations = gate.as_callback()(Plan.from_json(plan), scene_from_json(scene))
    assert [v.code for v in violations] == ["bad_camera"]
    assert all(isinstance(v, Violation) for v in violations)


def test_callback_returns_the_violations(gate: FeasibilityGate) -> None:
    scene, plan = load("reach_stem_blocked")
    check = camera_only(gate).as_callback()
    assert [v.code for v in check(Plan.from_json(plan), scene_from_json(scene))] == ["collision_rigid"]


def test_the_gate_has_one_typed_entry() -> None:
    """No raw-JSON screening beside screen_plan: the gate takes a Plan and an admitted Scene only."""
    assert not hasattr(FeasibilityGate, "screen")
    hints = FeasibilityGate.screen_plan.__annotations__
    assert (hints["plan"], hints["scene"]) == ("Plan", "Scene")


def test_a_bad_depth_source_is_a_bad_depth_violation_by_its_type(gate: FeasibilityGate) -> None:
    """The code comes from the error's type (motion/errors.py ``code``), not from its name."""
    scene, plan = load("reach_occluded_fruit")
    scene = {**scene, "depth_image": "missing-depth.npy"}
    (v,) = gate.as_callback()(*typed(plan, scene))
    assert v.code == "bad_depth" and v.message.startswith("the scene cannot be screened")


def test_the_screened_vocabulary_is_the_ontologys(gate: FeasibilityGate) -> None:
    """Every primitive of the decision schema moves an arm, and the gate screens each of them."""
    onto = Ontology.load()
    assert set(onto.primitives) == set(SCREENED_PRIMITIVES)
    assert gate.onto == onto


@pytest.mark.parametrize(
    ("action", "target", "code"),
    [({"primitive": "push", "arm": "secondary", "object_id": 3}, 1, "collision_rigid"),
     ({"primitive": "push", "arm": "secondary", "object_id": 2}, None, "push_degenerate"),
     ({"primitive": "push", "arm": "secondary", "object_id": 2, "displacement": -1}, 1,
      "bad_action"),
     ({"primitive": "wave", "arm": "primary", "object_id": 1}, 1, "bad_action"),
     ({"primitive": "approach", "arm": "primary", "object_id": 42}, 1, "unknown_object")],
)
def test_broken_actions_give_specific_codes(gate: FeasibilityGate, action: dict, target: Any,
                                            code: str) -> None:
    scene, _ = load("reach_occluded_fruit")
    report = gate.screen_plan(*typed({"task": "harvest", "target_id": target, "actions": [action]}, scene))
    assert codes(report) == [code] and report.violations[0].step == 1


def test_primary_side_is_configurable() -> None:
    gate = FeasibilityGate.create(seed=0, primary_side="left", mirror_roles=False)
    scene, plan = load("reach_occluded_fruit")
    report = gate.screen_plan(*typed(plan, scene))
    assert [a.side for a in report.actions] == ["right", "left"]
    assert report.primary_side == "left" and not report.mirrored
    with pytest.raises(TypeError, match="unknown gate settings"):
        FeasibilityGate.create(speed=3)


def test_start_configuration_is_a_parameter(gate: FeasibilityGate) -> None:
    scene, plan = load("reach_unreachable")
    q = np.array(gate.robot.q_home)
    report = gate.screen_plan(*typed(plan, scene), q_start=q)
    assert codes(report) == ["out_of_workspace"]


def test_mirrored_roles_reach_a_fruit_only_the_left_arm_can_reach(gate: FeasibilityGate) -> None:
    """A fruit far to the robot's left: primary = right fails, the mirrored roles pass and
    the report says the left arm approached; the plan JSON is not changed."""
    scene, _ = load("reach_occluded_fruit")
    scene = {**scene, "relations": [], "objects": [
        {"id": 1, "class": "fruit", "bbox": [150, 330, 210, 390], "score": 0.9,
         "attributes": ["red"], "depth": 0.7}]}
    plan = {"task": "harvest", "target_id": 1, "cooperation": False,
            "actions": [{"primitive": "approach", "arm": "primary", "object_id": 1}]}
    frozen = copy.deepcopy(plan)
    fixed = FeasibilityGate(gate.robot, gate.seed, replace(gate.config, mirror_roles=False))
    assert not fixed.screen_plan(*typed(plan, scene)).feasible
    report = gate.screen_plan(*typed(plan, scene))
    assert report.feasible and report.mirrored, report.to_text()
    assert report.sides == {"primary": "left", "secondary": "right"}
    assert report.actions[0].side == "left" and report.actions[0].arm == "primary"
    assert report.to_json()["arms"] == {"primary": "left", "secondary": "right", "mirrored": True}
    assert plan == frozen


def test_approach_orientations_screen_exactly_those_in_their_order(gate: FeasibilityGate) -> None:
    """MotionGateConfig.approach_orientations (the closed loop's aim): the approach screens only the
    named orientations, in order, and keeps the first feasible one, even where the camera-facing
    pose is feasible; FeasibilityGate.approach_goals gives the same poses."""
    scene, plan = load("reach_occluded_fruit")
    plan = {**plan, "cooperation": False, "actions": plan["actions"][1:]}  # the approach alone
    p, s = typed(plan, scene)
    names = ("tilt15_below", "tilt15_above", "camera")
    report = replace(gate, config=replace(gate.config, approach_orientations=names)).screen_plan(p, s)
    a = report.actions[0]
    assert report.feasible and a.orientation in names and a.orientation != "camera", report.to_text()
    assert a.orientations_tried == names.index(a.orientation) + 1
    goals = dict(gate.approach_goals(s, p.target_id, names))
    assert set(goals) == set(names)
    assert np.allclose(goals[a.orientation].pose.p, a.goals[0].goal.pose.p)
    assert np.allclose(goals[a.orientation].pose.R, a.goals[0].goal.pose.R)
    assert gate.approach_goals(s, 999, names) == ()
