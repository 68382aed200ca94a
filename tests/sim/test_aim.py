"""Aiming the approach (agrilogic/sim/aim.py): orientations ranked by blocked access rays, screened
by the real motion gate from the arms' joints, the first feasible one kept (the ray counts are
given here; tests/sim/test_push_loop.py casts them in MuJoCo)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from agrilogic.plan import Plan
from agrilogic.scene import scene_from_json
from agrilogic.sim.aim import AIMS, aim_approach, approach_only, orientation_names

pytest.importorskip("pinocchio")
pytest.importorskip("ompl")

from motion.feasibility import FeasibilityGate  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def gate() -> FeasibilityGate:
    return FeasibilityGate.create(seed=0)


def _case() -> tuple[Plan, Any]:
    scene = json.loads((EXAMPLES / "reach_occluded_fruit.json").read_text())
    plan = json.loads((EXAMPLES / "reach_occluded_fruit.plan.json").read_text())
    return Plan.from_json(plan), scene_from_json(scene)


def test_the_orientations_are_the_camera_facing_one_then_the_gates_tilts(gate: FeasibilityGate) -> None:
    names = orientation_names(gate)
    assert names[0] == "camera" and len(names) == 1 + 4 * len(gate.config.tool_tilts_deg)
    from agrilogic.cli.tilt_arg import AIM_CHOICES

    assert AIMS == ("none", "access") == AIM_CHOICES  # the CLIs' choices, kept without importing the sim layer


def test_approach_only_keeps_the_targets_approach() -> None:
    plan, _ = _case()
    alone = approach_only(plan)
    assert [a.primitive for a in alone.actions] == ["approach"] and alone.actions[0].object_id == plan.target_id


def test_the_least_blocked_feasible_orientation_is_kept_and_the_record_says_why(gate: FeasibilityGate) -> None:
    plan, scene = _case()
    goals = dict(gate.approach_goals(scene, plan.target_id, orientation_names(gate)))
    below = {n for n, g in goals.items() if g.pose.p[2] < goals["camera"].pose.p[2] - 1e-6}
    assert below  # the tilts from below put the TCP lower than the camera-facing pose

    def rays(p: np.ndarray) -> tuple[int, int]:  # a leaf hangs over the target: only poses below see it
        return (0, 1) if p[2] < goals["camera"].pose.p[2] - 1e-6 else (9, 0)

    report, aim = aim_approach(gate, approach_only(plan), scene, np.asarray(gate.robot.q_home), ("right", "left"),
                               "camera", 9, rays, "max_pushes")
    assert report is not None and aim.chosen in below and aim.side == "right", aim
    assert set(aim.screened) == below and aim.reason is None
    assert {n: (leaf, rigid) for n, leaf, rigid in aim.blocked}["camera"] == (9, 0)
    approach = next(r for r in report.actions if r.primitive == "approach")
    assert approach.orientation == aim.chosen and approach.path is not None
    out = aim.to_json()
    assert out["at"] == "max_pushes" and out["chosen"] == aim.chosen and len(out["blocked"]) == len(goals)
    # the orientations already tried are not screened again
    _, again = aim_approach(gate, approach_only(plan), scene, np.asarray(gate.robot.q_home), ("right",),
                            "camera", 9, rays, "after_approach", frozenset(below))
    assert again.chosen is None and again.screened == () and "fewer leaf-blocked rays" in str(again.reason)


def test_nothing_is_screened_when_no_orientation_sees_better(gate: FeasibilityGate) -> None:
    plan, scene = _case()
    report, aim = aim_approach(gate, approach_only(plan), scene, np.asarray(gate.robot.q_home), ("right",),
                               "camera", 3, lambda p: (3, 0), "no_push")
    assert report is None and aim.screened == () and aim.chosen is None
    assert aim.reason == "no approach orientation sees the target through fewer leaf-blocked rays"


def test_a_better_orientation_the_gate_cannot_reach_keeps_nothing(gate: FeasibilityGate) -> None:
    scene = scene_from_json(json.loads((EXAMPLES / "reach_unreachable.json").read_text()))
    plan = Plan.from_json({"cooperation": False,
                           **json.loads((EXAMPLES / "reach_unreachable.plan.json").read_text())})
    report, aim = aim_approach(gate, approach_only(plan), scene, np.asarray(gate.robot.q_home), ("right", "left"),
                               "camera", 9, lambda p: (0, 0), "max_pushes")
    assert report is None and aim.chosen is None and len(aim.screened) == len(orientation_names(gate))
    assert str(aim.reason).startswith("no better orientation is feasible for the motion gate: out_of_workspace")


def test_leaf_rays_rank_first_then_rigid_ones_and_each_orientation_tries_every_free_arm(
        gate: FeasibilityGate) -> None:
    """An orientation with a stem on its rays (rigid) but no leaf ranks before one with a leaf; a
    rigid-only orientation does not count as blocked for access; and the second arm is tried for the
    best orientation before the first arm gets a worse one."""
    plan, scene = _case()
    goals = dict(gate.approach_goals(scene, plan.target_id, orientation_names(gate)))
    zs = {n: float(g.pose.p[2]) for n, g in goals.items()}
    lowest = min(zs, key=zs.__getitem__)

    def rays(p: np.ndarray) -> tuple[int, int]:
        return (0, 3) if abs(float(p[2]) - zs[lowest]) < 1e-9 else (2, 0)

    _, aim = aim_approach(gate, approach_only(plan), scene, np.asarray(gate.robot.q_home), ("right", "left"),
                          "camera", 2, rays, "no_push")
    assert aim.screened == (lowest,)  # the others see as many leaf rays as the approach had
    _, none = aim_approach(gate, approach_only(plan), scene, np.asarray(gate.robot.q_home), ("right",),
                           "camera", 0, rays, "no_push")
    assert none.screened == () and none.chosen is None  # nothing has fewer than no leaf ray


def test_the_other_arm_gets_the_best_orientation_before_the_first_arm_a_worse_one(
        gate: FeasibilityGate, monkeypatch: pytest.MonkeyPatch) -> None:
    import agrilogic.sim.aim as aim_module

    plan, scene = _case()
    real = aim_module.screen_from
    calls: list[tuple[str, tuple[str, ...]]] = []

    def only_left_for_the_best(gate_: Any, plan_: Any, scene_: Any, q: Any, side: str, orientations: Any = ()) -> Any:
        calls.append((side, tuple(orientations)))
        report = real(gate_, plan_, scene_, q, side, orientations=orientations)
        if side == "right" and tuple(orientations) == ("tilt15_below",):  # the primary cannot take the best
            import dataclasses

            from agrilogic.violation import Violation
            bad = Violation("feasibility", "error", "ik_unreachable", "made unreachable", (), "test", 1)
            return dataclasses.replace(report, violations=(*report.violations, bad))
        return report

    monkeypatch.setattr(aim_module, "screen_from", only_left_for_the_best)
    rank = {"tilt15_below": 0, "tilt15_above": 1}

    def rays(p: np.ndarray) -> tuple[int, int]:
        goals = dict(gate.approach_goals(scene, plan.target_id, orientation_names(gate)))
        name = next(n for n, g in goals.items() if np.allclose(g.pose.p, p))
        return (rank.get(name, 9), 0)

    report, aim = aim_approach(gate, approach_only(plan), scene, np.asarray(gate.robot.q_home), ("right", "left"),
                               "camera", 9, rays, "max_pushes")
    assert calls[:2] == [("right", ("tilt15_below",)), ("left", ("tilt15_below",))]
    assert report is not None and (aim.chosen, aim.side) != ("tilt15_below", "right")
    if aim.chosen != "tilt15_below":  # the left arm could not reach it either: the next orientation, primary first
        assert calls[2] == ("right", ("tilt15_above",)) and (aim.chosen, aim.side) == ("tilt15_above", "right")
