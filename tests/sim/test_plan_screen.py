"""What the execution asks of the motion gate (agrilogic/sim/plan_screen.py), and the typed boundary
between eval/, sim/ and motion/: plans and scenes cross it as Plan and Scene values, never as dicts."""

from __future__ import annotations

import typing
from collections.abc import Callable, Sequence
from typing import Any

import pytest

from agrilogic.eval.trial.counterfactual import add_no_push, no_push_counterfactual, no_push_plan
from agrilogic.plan import Action, Plan
from agrilogic.scene import Scene
from agrilogic.sim.executable import executable_reasons, points_b, visible_fraction
from agrilogic.sim.execute import execute_plan
from agrilogic.sim.plan_screen import motion_gate, screen_from
from agrilogic.sim.push_loop import Reviser, run_actions
from agrilogic.sim.revise import ClingoReviser, loop_config
from agrilogic.sim.robot_plan import execute_robot_plan
from motion.feasibility import FeasibilityGate

#: Every function that hands a plan or a scene across the boundary, with the parameters it takes them in.
TYPED: list[tuple[Callable[..., Any], tuple[str, ...]]] = [
    (FeasibilityGate.screen_plan, ("plan", "scene")), (execute_plan, ("plan", "scene")),
    (execute_robot_plan, ("plan", "scene")), (run_actions, ("plan", "scene")), (screen_from, ("plan", "scene")),
    (executable_reasons, ("plan",)), (points_b, ("scene",)), (visible_fraction, ("scene",)),
    (ClingoReviser.__init__, ("plan",)), (ClingoReviser.__call__, ("executed", "scene")),
    (Reviser.__call__, ("executed", "scene")), (loop_config, ("plan",)),
    (no_push_plan, ("plan",)), (no_push_counterfactual, ("plan", "scene")), (add_no_push, ("plan", "scene")),
]


@pytest.mark.parametrize(("func", "params"), TYPED, ids=lambda x: getattr(x, "__qualname__", str(x)))
def test_plans_and_scenes_cross_the_boundary_typed(func: Callable[..., Any], params: tuple[str, ...]) -> None:
    hints = typing.get_type_hints(func)
    for name in params:
        allowed = {"plan": {Plan, Plan | None}, "scene": {Scene, Scene | None},
                   "executed": {Sequence[Action]}}[name]
        assert hints[name] in allowed, f"{func.__qualname__}({name}: {hints[name]})"


def test_the_raw_json_screening_is_gone() -> None:
    assert not hasattr(FeasibilityGate, "screen")


pinocchio = pytest.importorskip("pinocchio")


def test_motion_gate_unwraps_a_trials_screening() -> None:
    gate = FeasibilityGate.create(seed=0)

    class Wrapper:  # a trial's Screening holds the gate as ``gate``
        def __init__(self, inner: FeasibilityGate | None) -> None:
            self.gate, self.robot = inner, gate.robot

        def screen_plan(self, plan: Plan, scene: Scene, scene_dir: Any = None, q_start: Any = None) -> Any:
            raise AssertionError("not asked")

    assert motion_gate(gate) is gate and motion_gate(Wrapper(gate)) is gate
    with pytest.raises(TypeError, match="no motion gate"):
        motion_gate(Wrapper(None))
