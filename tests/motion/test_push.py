"""Push screening (motion/push.py) on a generated scene where the literal Eq. (27) push's
pre-contact pose puts the gripper on the target fruit and the clearing push does not."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("ompl")

from agrilogic.plan import Plan  # noqa: E402
from agrilogic.scene import Scene, scene_from_json  # noqa: E402
from motion.feasibility import FeasibilityGate  # noqa: E402


def typed(plan: dict[str, Any], scene: dict[str, Any]) -> tuple[Plan, Scene]:
    """A plan and a scene document as the gate takes them: a typed Plan and an admitted Scene."""
    return Plan.from_json(plan), scene_from_json(scene)

# ripe_leaf_occluded seed 1 at 320x180 (agrilogic.sim), the vision-derived scene JSON
FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "push_eq27_touches_target.json"


@pytest.fixture(scope="module")
def gate(tmp_path_factory: pytest.TempPathFactory) -> FeasibilityGate:
    from motion.embedded import embedded_urdf

    path = tmp_path_factory.mktemp("robot") / "embedded.urdf"
    path.write_text(embedded_urdf())
    return FeasibilityGate.create(robot=path, seed=1)


def _case() -> tuple[dict[str, Any], dict[str, Any]]:
    doc = json.loads(FIXTURE.read_text())
    target, leaf = doc["labels"]["target_id"], doc["labels"]["flexible_occluders"][0]
    plan = {"task": "harvest", "target_id": target, "cooperation": True,
            "actions": [{"primitive": "push", "arm": "secondary", "object_id": leaf,
                         "displacement": 0.08},
                        {"primitive": "approach", "arm": "primary", "object_id": target}]}
    return doc["scene"], plan


def test_eq27_precontact_touches_the_target_and_the_clearing_push_does_not(
        gate: FeasibilityGate) -> None:
    scene, plan = _case()
    paper = dataclasses.replace(gate, config=dataclasses.replace(
        gate.config, push_direction="paper", mirror_roles=False))
    rep = paper.screen_plan(*typed(plan, scene))
    push = rep.actions[0]
    assert not push.feasible and push.push_candidate == "paper"
    v = push.violations[0]
    assert v.code == "collision_rigid" and plan["target_id"] in v.objects
    assert "pre-contact" in v.message
    clearing = dataclasses.replace(gate, config=dataclasses.replace(gate.config,
                                                                    mirror_roles=False))
    rep = clearing.screen_plan(*typed(plan, scene))
    assert rep.feasible, rep.to_text()
    push = rep.actions[0]
    assert push.push_candidate in ("away", "up_away", "up", "side_away")
    assert push.push_candidates_tried >= 1 and push.predicted_clearance is not None
    assert rep.to_json()["actions"][0]["push"]["direction"] == push.push_candidate


def test_unknown_push_direction_is_refused() -> None:
    from motion.feasibility import MotionGateConfig

    with pytest.raises(ValueError, match="push_direction"):
        MotionGateConfig(push_direction="sideways")


def test_push_start_skips_directions_and_reports_when_none_is_left(gate: FeasibilityGate) -> None:
    """The gate's backtracking (motion/feasibility.py): screening resumes after the kept
    direction; past the last one the push is push_degenerate."""
    from motion.camera import camera_from_scene
    from motion.feasibility import FeasibilityGate as Gate
    from motion.scene3d import reconstruct

    scene, plan = _case()
    clearing = dataclasses.replace(gate, config=dataclasses.replace(gate.config,
                                                                    mirror_roles=False))
    first = clearing.screen_plan(*typed(plan, scene))
    kept = first.actions[0].push_candidates_tried
    camera = camera_from_scene(scene, clearing.robot.T_base_head_camera,
                               clearing.config.intrinsics)
    geometry = reconstruct(scene, camera)
    q0 = clearing.robot.q_home
    actions = typed(plan, scene)[0].actions
    again, _ = Gate._screen_once(clearing, geometry, q0, actions, plan["target_id"],
                                 "right", {1: kept})
    assert again[0].push_candidates_tried > kept or not again[0].feasible
    none, _ = Gate._screen_once(clearing, geometry, q0, actions, plan["target_id"],
                                "right", {1: 10**6})
    assert [v.code for v in none[0].violations] == ["push_degenerate"]
    assert "no push direction" in none[0].violations[0].message


def test_ranked_keeps_the_candidate_with_the_best_calibrated_clearance_first(gate: FeasibilityGate) -> None:
    from motion.clearing import calibrated_clearance, clearance_tier

    scene, plan = _case()
    ranked = dataclasses.replace(gate, config=dataclasses.replace(gate.config, mirror_roles=False,
                                                                 push_direction="ranked"))
    push = ranked.screen_plan(*typed(plan, scene)).actions[0]
    clearing = dataclasses.replace(ranked, config=dataclasses.replace(ranked.config, push_direction="clearing"))
    today = clearing.screen_plan(*typed(plan, scene)).actions[0]
    assert push.feasible and today.feasible

    def rank(r: Any) -> tuple[int, float]:
        return (clearance_tier(r.push_candidate, r.predicted_clearance),
                -calibrated_clearance(r.push_candidate, r.predicted_clearance))

    assert rank(push) <= rank(today)


def test_ranked_gives_the_push_to_the_other_arm_when_the_kept_one_is_predicted_not_to_clear(
        gate: FeasibilityGate, monkeypatch: pytest.MonkeyPatch) -> None:
    """MotionGateConfig.clearing_pusher: the kept push's direction made to predict no gain (as side_away
    does), the plan is screened with the roles swapped and kept there; under clearing it is not."""
    import motion.feasibility as feasibility
    from motion.clearing import calibrated_clearance

    scene, plan = _case()
    ranked = dataclasses.replace(gate, config=dataclasses.replace(gate.config, mirror_roles=False,
                                                                 push_direction="ranked"))
    base = ranked.screen_plan(*typed(plan, scene))
    kept = base.actions[0].push_candidate
    assert base.feasible and not base.mirrored and kept is not None

    def never_clears(name: str, predicted: float) -> float:
        return 0.0 if name == kept else max(0.1, calibrated_clearance(name, predicted))

    monkeypatch.setattr(feasibility, "calibrated_clearance", never_clears)
    switched = ranked.screen_plan(*typed(plan, scene))
    assert switched.feasible and switched.mirrored and switched.primary_side != base.primary_side
    assert switched.actions[0].side != base.actions[0].side
    off = dataclasses.replace(ranked, config=dataclasses.replace(ranked.config, clearing_pusher=False))
    assert off.screen_plan(*typed(plan, scene)).primary_side == base.primary_side
    today = dataclasses.replace(ranked, config=dataclasses.replace(ranked.config, push_direction="clearing"))
    assert not today.screen_plan(*typed(plan, scene)).mirrored


def test_directions_already_pushed_are_screened_last(gate: FeasibilityGate) -> None:
    """MotionGateConfig.tried_pushes (the closed loop's revisions): a push of the same leaf keeps
    another direction family first; a push of another object is unaffected."""
    from motion.push import direction_family
    scene, plan = _case()
    clearing = dataclasses.replace(gate, config=dataclasses.replace(gate.config, mirror_roles=False))
    first = clearing.screen_plan(*typed(plan, scene)).actions[0].push_candidate
    leaf = plan["actions"][0]["object_id"]
    again = dataclasses.replace(clearing, config=dataclasses.replace(clearing.config,
                                                                    tried_pushes=((leaf, first),)))
    push = again.screen_plan(*typed(plan, scene)).actions[0]  # (the approach may then fail from its hold)
    assert push.feasible and direction_family(push.push_candidate) != direction_family(first)
    assert direction_family("side_away_blade_long") == "side_away" == direction_family("side_away_sweep")
    other = dataclasses.replace(clearing, config=dataclasses.replace(clearing.config,
                                                                    tried_pushes=((leaf + 1000, first),)))
    assert other.screen_plan(*typed(plan, scene)).actions[0].push_candidate == first


# ripe_leaf_occluded seed 0 at 320x180 (agrilogic.sim), the vision-derived scene JSON
HOLD_FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "push_hold_blocks_approach.json"
RBY1 = Path(__file__).resolve().parents[3] / "shared" / "robots" / "rby1a" / "model.urdf"


@pytest.mark.skipif(not RBY1.is_file(), reason="../shared RB-Y1 URDF absent")
def test_rby1_old_hold_pose_blocks_the_approach_and_the_hold_out_of_the_corridor_does_not(
        monkeypatch: pytest.MonkeyPatch) -> None:
    import motion.push as push

    doc = json.loads(HOLD_FIXTURE.read_text())
    target, leaf = doc["labels"]["target_id"], doc["labels"]["flexible_occluders"][0]
    plan = {"task": "harvest", "target_id": target, "cooperation": True,
            "actions": [{"primitive": "push", "arm": "secondary", "object_id": leaf,
                         "displacement": 0.08},
                        {"primitive": "approach", "arm": "primary", "object_id": target}]}
    gate = FeasibilityGate.create(robot=RBY1, seed=0, mirror_roles=False, tool_tilts_deg=())
    with monkeypatch.context() as m:  # the push of before: no hold clearance, 0.045-m edge
        m.setattr(push, "hold_clearance_m", lambda robot, side: None)
        m.setattr(push, "edge_clearance_m", lambda robot, side: 0.045)
        old = dataclasses.replace(gate, config=dataclasses.replace(
            gate.config, avoid_pushed_leaf=False)).screen_plan(*typed(plan, doc["scene"]))
    assert old.actions[0].feasible and not old.feasible
    v = old.actions[1].violations[0]
    assert v.code == "self_collision" and "link_right_arm" in (v.detail or "")
    assert "link_left_arm" in (v.detail or "")  # the approaching arm meets the holding one
    assert old.actions[0].hold_axis_m is not None and old.actions[0].hold_axis_m < 0.12
    # the camera-facing tool reaches a hold out of the corridor only from a start inside the
    # blade, which the RB-Y1's wrist is not given (BLADE_TOOL_RADIUS_MAX_M) ...
    fixed = gate.screen_plan(*typed(plan, doc["scene"]))
    assert not fixed.feasible and fixed.actions[0].violations
    with monkeypatch.context() as m:  # ... as it was before that rule
        m.setattr(push, "BLADE_TOOL_RADIUS_MAX_M", 1.0)
        rep = gate.screen_plan(*typed(plan, doc["scene"]))
    assert rep.feasible, rep.to_text()
    held = rep.actions[0]
    assert held.hold_axis_m is not None and held.hold_axis_m >= push.hold_clearance_m(
        gate.robot, "left") - 1e-3
    assert held.push_candidate is not None and held.push_candidate.endswith("_long")
    assert held.push_length_m is not None and rep.to_json()["actions"][0]["push"]["length_m"] \
        == held.push_length_m
    # with tilted tools (the default) the plain edge start is kept: the hold is nearer the
    # approach axis than the wrists allow, and the approaching arm tilts away from it
    tilted = FeasibilityGate.create(robot=RBY1, seed=0, mirror_roles=False).screen_plan(*typed(plan, doc["scene"]))
    assert tilted.feasible, tilted.to_text()
    push_, approach = tilted.actions
    assert push_.push_candidate is not None and "_long" not in push_.push_candidate
    assert push_.hold_axis_m is not None and push_.hold_axis_m < push.hold_clearance_m(gate.robot, "left")
    assert approach.orientation is not None and approach.orientation.startswith("tilt")


def test_leaf_obstacles_are_the_leaves_boxes_at_their_depth() -> None:
    from motion.camera import camera_from_scene
    from motion.collision import LEAF_HALF_THICKNESS_M, leaf_obstacles
    from motion.robot import RobotConfig
    from motion.scene3d import reconstruct

    doc = json.loads(HOLD_FIXTURE.read_text())
    leaf = doc["labels"]["flexible_occluders"][0]
    geo = reconstruct(doc["scene"], camera_from_scene(doc["scene"], np.eye(4)), None)
    boxes = {o.object_id: o for o in leaf_obstacles(geo)}
    g = geo.get(leaf)
    assert g is not None and leaf in boxes and all(o.flexible for o in boxes.values())
    assert boxes[leaf].half_extents_m == (g.half_width_m, g.half_height_m,
                                          LEAF_HALF_THICKNESS_M)
    assert np.allclose(boxes[leaf].segment_base[0], g.p_base)
    assert RobotConfig().primary_side == "right"


def test_tool_orientations_order_the_candidates_by_tool_size() -> None:
    """A small tool screens every direction with the camera-facing tool first; a large one
    (the RB-Y1's wrist) screens the plain edge starts with every orientation, then the edge
    starts carried further, and never a start inside the blade, which drags the leaf with a
    large tool (motion/push.py:with_tilts)."""
    from types import SimpleNamespace

    from motion.clearing import PushCandidate
    from motion.primitives import Goal, Pose, camera_facing_rotation
    from motion.push import BLADE_TOOL_RADIUS_MAX_M, with_tilts

    R = camera_facing_rotation(np.array([1.0, 0.0, 0.0]))  # noqa: N806
    goal = Goal("push_precontact", Pose(R, np.zeros(3)))
    cands = tuple(PushCandidate(n, np.array([0.0, 1.0, 0.0]), goal, goal, 0.5)
                  for n in ("up", "away", "up_long", "up_blade", "away_blade_long", "up_sweep"))
    ctx = SimpleNamespace(R_ee_base=R, tool_tilts_deg=(15.0,))
    small = [(c.name, c.orientation) for c in with_tilts(ctx, cands, 0.04)]  # type: ignore[arg-type]
    assert small[:6] == [(n, "camera") for n in
                         ("up", "away", "up_long", "up_blade", "away_blade_long", "up_sweep")]
    assert len(small) == 6 * 5 and small[6] == ("up", "tilt15_below")
    large = [(c.name, c.orientation) for c in with_tilts(ctx, cands, 0.075)]  # type: ignore[arg-type]
    assert large[:2] == [("up", "camera"), ("away", "camera")] and large[2] == ("up", "tilt15_below")
    assert large[10:] == [("up_long", o) for o in ("camera", "tilt15_below", "tilt15_above",
                                                   "tilt15_right", "tilt15_left")]
    assert not any("_blade" in n or "_sweep" in n for n, _ in large)
    tilted = with_tilts(ctx, cands, 0.075)[2]  # type: ignore[arg-type]
    assert not np.allclose(tilted.precontact.pose.R, R) and np.allclose(tilted.precontact.pose.p, 0)
    assert 0.04 <= BLADE_TOOL_RADIUS_MAX_M < 0.075


def test_a_large_tool_screens_the_sideways_pushes_last() -> None:
    """With the RB-Y1's wrist, ``side_away`` (and its carried-further form) comes after every
    other direction, whatever the predicted clearance ordered first; a small tool keeps the
    clearance order, plain starts before carried ones (motion/push.py:with_tilts)."""
    from types import SimpleNamespace

    from motion.clearing import PushCandidate
    from motion.primitives import Goal, Pose, camera_facing_rotation
    from motion.push import with_tilts

    R = camera_facing_rotation(np.array([1.0, 0.0, 0.0]))  # noqa: N806
    goal = Goal("push_precontact", Pose(R, np.zeros(3)))
    names = ("side_away", "up", "side_away_long", "away_long", "away")  # best-predicted first
    cands = tuple(PushCandidate(n, np.array([0.0, 1.0, 0.0]), goal, goal, 0.5) for n in names)
    ctx = SimpleNamespace(R_ee_base=R, tool_tilts_deg=())
    large = [c.name for c in with_tilts(ctx, cands, 0.075)]  # type: ignore[arg-type]
    assert large == ["up", "away", "away_long", "side_away", "side_away_long"]
    small = [c.name for c in with_tilts(ctx, cands, 0.04)]  # type: ignore[arg-type]
    assert small == ["side_away", "up", "away", "side_away_long", "away_long"]
