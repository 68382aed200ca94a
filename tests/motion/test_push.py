"""Push screening (motion/push.py) on a generated scene where the literal Eq. (27) push's
pre-contact pose puts the gripper on the target fruit and the clearing push does not."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("pinocchio")
pytest.importorskip("ompl")

from motion.feasibility import FeasibilityGate  # noqa: E402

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
    rep = paper.screen(plan, scene)
    push = rep.actions[0]
    assert not push.feasible and push.push_candidate == "paper"
    v = push.violations[0]
    assert v.code == "collision_rigid" and plan["target_id"] in v.objects
    assert "pre-contact" in v.message
    clearing = dataclasses.replace(gate, config=dataclasses.replace(gate.config,
                                                                    mirror_roles=False))
    rep = clearing.screen(plan, scene)
    assert rep.feasible, rep.to_text()
    push = rep.actions[0]
    assert push.push_candidate in ("away", "up_away", "up", "side_away")
    assert push.push_candidates_tried >= 1 and push.predicted_clearance is not None
    assert rep.to_json()["actions"][0]["push"]["direction"] == push.push_candidate


def test_unknown_push_direction_is_refused() -> None:
    from motion.feasibility import GateConfig

    with pytest.raises(ValueError, match="push_direction"):
        GateConfig(push_direction="sideways")


def test_push_start_skips_directions_and_reports_when_none_is_left(gate: FeasibilityGate) -> None:
    """The gate's backtracking (motion/feasibility.py): screening resumes after the kept
    direction; past the last one the push is push_degenerate."""
    from motion.camera import camera_from_scene
    from motion.feasibility import FeasibilityGate as Gate
    from motion.scene3d import reconstruct

    scene, plan = _case()
    clearing = dataclasses.replace(gate, config=dataclasses.replace(gate.config,
                                                                    mirror_roles=False))
    first = clearing.screen(plan, scene)
    kept = first.actions[0].push_candidates_tried
    camera = camera_from_scene(scene, clearing.robot.T_base_head_camera,
                               clearing.config.intrinsics)
    geometry = reconstruct(scene, camera)
    q0 = clearing.robot.q_home
    again, _ = Gate._screen_once(clearing, geometry, q0, plan["actions"], plan["target_id"],
                                 "right", {1: kept})
    assert again[0].push_candidates_tried > kept or not again[0].feasible
    none, _ = Gate._screen_once(clearing, geometry, q0, plan["actions"], plan["target_id"],
                                "right", {1: 99})
    assert [v.code for v in none[0].violations] == ["push_degenerate"]
    assert "no push direction" in none[0].violations[0].message
