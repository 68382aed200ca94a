"""What the robot's execution asks of the motion gate (agrilogic/sim/robot_plan.py, push_loop.py).

The execution screens a :class:`~agrilogic.plan.Plan` on an admitted :class:`~agrilogic.scene.Scene`
through :class:`PlanScreen`: the motion gate itself (``motion.feasibility.FeasibilityGate``) or a
trial's ``Screening`` (agrilogic/eval/trial/motion_check.py), which wraps the gate and reuses the
verdict the planner already got. A revision of the closed loop is screened from the arms' present
joints by the gate itself (:func:`screen_from`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

from agrilogic.plan import Plan
from agrilogic.scene import Scene
from motion.camera import FloatArray
from motion.feasibility import FeasibilityGate
from motion.report import FeasibilityReport
from motion.robot import RobotModel


class PlanScreen(Protocol):
    """The robot model and one screening of a plan on a scene."""

    @property
    def robot(self) -> RobotModel: ...

    def screen_plan(self, plan: Plan, scene: Scene, scene_dir: str | Path | None = None,
                    q_start: FloatArray | None = None) -> FeasibilityReport: ...


def motion_gate(gate: PlanScreen) -> FeasibilityGate:
    """The motion gate itself: ``gate``, or the gate a trial's ``Screening`` wraps (its ``gate``).

    Raises:
        TypeError: ``gate`` is no motion gate and wraps none.
    """
    raw = gate if isinstance(gate, FeasibilityGate) else getattr(gate, "gate", None)
    if not isinstance(raw, FeasibilityGate):
        raise TypeError(f"{type(gate).__name__} is no motion gate and wraps none")
    return raw


def screen_from(gate: PlanScreen, plan: Plan, scene: Scene, q_start: FloatArray,
                primary_side: str, tried: Sequence[tuple[int, str]] = (),
                orientations: Sequence[str] = ()) -> FeasibilityReport:
    """The motion gate's report for ``plan`` from ``q_start``, the roles kept (no mirroring);
    ``tried``: (object id, direction) pushes already executed, screened after the others;
    ``orientations``: when given, the only approach orientations screened, in this order
    (``MotionGateConfig.approach_orientations``)."""
    raw = motion_gate(gate)
    cfg = raw.config
    fixed = dataclasses.replace(cfg, mirror_roles=False, tried_pushes=tuple(tried),
                                approach_orientations=tuple(orientations),
                                robot=dataclasses.replace(cfg.robot, primary_side=primary_side))
    return dataclasses.replace(raw, config=fixed).screen_plan(plan, scene, q_start=q_start)


__all__ = ["PlanScreen", "motion_gate", "screen_from"]
