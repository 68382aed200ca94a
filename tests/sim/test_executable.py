"""What the simulator refuses before an arm moves: tokens outside the ontology, objects not in
the scene, a push without a target or on the target itself (the verifier's rule), out of reach."""

from __future__ import annotations

import numpy as np
import pytest

from agrilogic.ontology import Ontology
from agrilogic.plan import Action, Plan
from agrilogic.scene import Scene, SceneObject
from agrilogic.sim.executable import (
    Unexecutable,
    executable_reasons,
    points_b,
    pushes_on_target,
    visible_fraction,
)
from agrilogic.sim.outcome import ExecConfig

T_BASE_CAMERA = np.eye(4)
T_BASE_CAMERA[:3, 3] = (0.1, 0.0, 1.0)


def _object(oid: int, centre: list[float], part: int, visible: float) -> SceneObject:
    return SceneObject(oid, "leaf", (0.0, 0.0, 1.0, 1.0),
                       extras={"center_3d": centre, "sim_part": part, "visible_fraction": visible})


GRAPH = Scene("s", (_object(1, [0.5, -0.2, 0.2], 7, 0.25), _object(2, [0.45, -0.15, 0.2], 8, 1.0),
                    _object(3, [3.0, 0.0, 0.0], 9, 1.0)), (),
              extras={"camera": {"T_base_camera": T_BASE_CAMERA.tolist()}})
APPROACH_1 = {"primitive": "approach", "arm": "primary", "object_id": 1}


def _plan(*actions: dict[str, object], target: int | None = 1) -> Plan:
    return Plan.from_json({"task": "harvest", "target_id": target, "cooperation": True, "actions": list(actions)})


def _texts(reasons: list[Unexecutable]) -> list[str]:
    return [r.message for r in reasons]


def test_points_are_mapped_to_the_base_frame_eq_25() -> None:
    pts = points_b(GRAPH)
    assert set(pts) == {1, 2, 3}
    assert pts[1] == pytest.approx([0.6, -0.2, 1.2])


def test_visible_fraction_is_read_by_sim_part() -> None:
    assert visible_fraction(GRAPH, 7) == 0.25 and visible_fraction(GRAPH, None) == 0.0


def test_a_plan_the_simulator_can_execute_has_no_reasons() -> None:
    plan = _plan({"primitive": "push", "arm": "secondary", "object_id": 2},
                 {"primitive": "approach", "arm": "primary", "object_id": 1})
    assert executable_reasons(plan, ExecConfig(), points_b(GRAPH)) == []


def test_vocabulary_comes_from_the_ontology() -> None:
    onto = Ontology.load()
    plan = _plan({"primitive": "wave", "arm": "left", "object_id": 1})
    reasons = executable_reasons(plan, ExecConfig(), points_b(GRAPH), onto=onto)
    assert _texts(reasons) == ["action 0: unknown primitive 'wave'", "action 0: unknown arm 'left'"]
    assert [(r.code, r.step) for r in reasons] == [("unknown_primitive", 1), ("unknown_arm", 1)]
    assert "wave" not in onto.primitives and "left" not in onto.arms


def test_missing_objects_targets_and_reach() -> None:
    pts = points_b(GRAPH)
    assert executable_reasons(_plan(), ExecConfig(), pts) == [
        Unexecutable("no_actions", None, "plan has no actions to execute")]
    missing = _plan({"primitive": "approach", "arm": "primary", "object_id": 99})
    assert executable_reasons(missing, ExecConfig(), pts) == [
        Unexecutable("not_in_scene", 1, "action 0: object 99 is not in the scene")]
    no_target = _plan({"primitive": "push", "arm": "secondary", "object_id": 2}, target=None)
    assert executable_reasons(no_target, ExecConfig(), pts) == [
        Unexecutable("push_without_target", 1, "action 0: push needs a target_id other than the occluder")]
    far = _plan(APPROACH_1, {"primitive": "approach", "arm": "primary", "object_id": 3})
    assert executable_reasons(far, ExecConfig(), pts) == [
        Unexecutable("out_of_reach", 2, "action 1: object 3 is out of the primary arm's reach")]
    assert executable_reasons(far, ExecConfig(), pts, reach=False) == []


def test_a_push_on_the_target_is_found_by_the_verifiers_rule() -> None:
    plan = _plan({"primitive": "approach", "arm": "primary", "object_id": 1},
                 {"primitive": "push", "arm": "secondary", "object_id": 1})
    assert _texts(executable_reasons(plan, ExecConfig(), points_b(GRAPH))) == [
        "action 1: push needs a target_id other than the occluder"]
    asked = Plan("harvest", 1, True, (Action("push", "secondary", 2), Action("push", "primary", 1)))
    assert pushes_on_target(asked) == frozenset({2})  # asp/verify/precondition.lp: push_on_target


def test_the_default_push_is_the_one_of_asp_domain() -> None:
    from agrilogic.sim.executable import default_push_m
    from agrilogic.solver.ruleset import RuleSet

    assert default_push_m() == pytest.approx(0.08)  # #const push_displacement_mm = 80
    assert default_push_m(RuleSet.load(consts=("push_displacement_mm=50",))) == pytest.approx(0.05)


def test_the_proxys_per_arm_geometry_covers_exactly_the_ontologys_arms() -> None:
    from agrilogic.sim.executable import SHOULDER_B
    from agrilogic.sim.mjcf import TOOL_HOME_B

    arms = set(Ontology.load().arms)
    assert set(SHOULDER_B) == arms and set(TOOL_HOME_B) == arms


def test_the_simulator_asks_the_rules_the_plan_was_verified_with(tmp_path) -> None:
    from agrilogic.solver.ruleset import RuleSet, packaged_dir

    packaged = (packaged_dir() / "verify" / "precondition.lp").read_text(encoding="utf-8")
    start = packaged.index("% A push never acts on the target itself.")
    end = packaged.index("% A push displacement lies in")
    override = tmp_path / "precondition.lp"  # a user's --replace-rules file without push_on_target
    override.write_text(packaged[:start] + packaged[end:], encoding="utf-8")
    plan = _plan({"primitive": "approach", "arm": "primary", "object_id": 1},
                 {"primitive": "push", "arm": "secondary", "object_id": 1})
    assert executable_reasons(plan, ExecConfig(), points_b(GRAPH)) != []
    replaced = RuleSet.load(replace=[f"verify/precondition.lp={override}"])
    assert executable_reasons(plan, ExecConfig(rules=replaced), points_b(GRAPH)) == []
