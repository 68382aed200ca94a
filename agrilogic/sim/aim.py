"""Aiming the approach where the view is blocked (``--aim access``; docs/sim.md "The closed loop").

The closed loop looks again after the primary arm approached its target
(agrilogic/sim/loop_aim.py). When the access rays (agrilogic/sim/access.py) from the gripper
meet a leaf, the loop casts the same rays from every approach pose the gate can screen on that target: Eq.
(26)'s camera-facing R_EE^B and the tool tilts of motion/tilt.py (``MotionGateConfig.tool_tilts_deg``),
each Δ_app from the target. The orientations with fewer leaf-blocked rays than the one the approach
has are then screened by the motion gate from the arms' joints, fewest first (then fewest rays on a
rigid organ), each with the primary arm and then the other arm where it is free, and the first
feasible one replaces the approach (``MotionGateConfig.approach_orientations``). Nothing moves that
the gate did not screen, and the verified plan is unchanged: the approach's tool orientation is a
motion choice, not a FACT the rules in ``asp/`` constrain.

Which rays are blocked is the simulator's measurement, the look of ``--perception gt`` (the same
rays the success rule casts at the approach); under a perception model's own look the loop does
not aim (``LoopConfig.look``): its scene graph gives no access rays.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from agrilogic.errors import AgrilogicError
from agrilogic.plan import Plan
from agrilogic.scene import Scene
from agrilogic.sim.plan_screen import PlanScreen, motion_gate, screen_from
from motion.camera import FloatArray
from motion.report import FeasibilityReport
from motion.tilt import tilted_orientations

AIMS = ("none", "access")
# Blocked access rays seen from a pose: (rays that meet a leaf first, rays that meet a rigid organ
# first), agrilogic/sim/access.py. Access needs no leaf on a ray; a rigid organ on one is the gate's
# concern (collision), so orientations rank by leaf rays, then by rigid ones.
RayCount = Callable[[np.ndarray], tuple[int, int]]


@dataclass(frozen=True)
class Aim:
    """One aim: where it happened, the orientation screened before and its leaf-blocked rays, each
    orientation's (leaf-blocked, rigid-blocked) rays (the camera-facing one and the tilts, in the gate's order), the
    orientations screened, the one kept (None: none feasible, or none better), the arm that
    approaches with it, and why none was kept."""

    at: str  # after_approach: the look after an approach that met a leaf (agrilogic/sim/loop_aim.py)
    before: str | None
    blocked_before: int
    blocked: tuple[tuple[str, int, int], ...]  # (orientation, leaf-blocked rays, rigid-blocked rays)
    screened: tuple[str, ...]
    chosen: str | None
    side: str | None  # the arm that approaches with it
    reason: str | None
    screening_ms: float

    def to_json(self) -> dict[str, object]:
        return {"at": self.at, "before": self.before, "blocked_before": self.blocked_before,
                "blocked": [list(b) for b in self.blocked], "screened": list(self.screened),
                "chosen": self.chosen, "side": self.side, "reason": self.reason,
                "screening_ms": round(self.screening_ms, 1)}


def orientation_names(gate: PlanScreen) -> tuple[str, ...]:
    """The approach orientations the gate can screen: ``camera``, then each tilt towards four sides."""
    return tuple(n for n, _ in tilted_orientations(np.eye(3), motion_gate(gate).config.tool_tilts_deg))


def aim_approach(gate: PlanScreen, plan: Plan, scene: Scene, q_now: FloatArray, sides: Sequence[str],
                 before: str | None, blocked_before: int, rays: RayCount, at: str,
                 tried: frozenset[str] = frozenset()) -> tuple[FeasibilityReport | None, Aim]:
    """Re-screen ``plan`` (its approach alone, on ``scene``, the look's) with the orientations not in
    ``tried`` through which ``rays`` finds fewer leaf-blocked rays than ``before`` had (``blocked_before``;
    fewest first, then fewest rigid-blocked, then the gate's order), each with every arm of ``sides`` as
    the approaching one in turn (the primary first); the first feasible report, or None, and the record
    of the aim."""
    target = plan.target_id
    names = orientation_names(gate)
    goals = motion_gate(gate).approach_goals(scene, target, names) if target is not None else ()
    blocked = tuple((name, *rays(np.asarray(goal.pose.p, dtype=np.float64))) for name, goal in goals)
    better = tuple(n for _, _, i, n in sorted((leaf, rigid, i, n) for i, (n, leaf, rigid) in enumerate(blocked)
                                              if leaf < blocked_before and n not in tried))
    t0 = time.perf_counter()

    def record(chosen: str | None, side: str | None, reason: str | None) -> Aim:
        return Aim(at, before, blocked_before, blocked, better, chosen, side, reason,
                   (time.perf_counter() - t0) * 1e3)

    if not better:
        return None, record(None, None, "no approach orientation sees the target through fewer leaf-blocked rays")
    first: str | None = None
    for name in better:  # the least blocked orientation first, each with every free arm
        for side in sides:
            try:
                report = screen_from(gate, plan, scene, q_now, side, orientations=(name,))
            except AgrilogicError as exc:
                first = first or exc.one_line()
                continue
            errors = [f"{v.code}: {v.message}" for v in report.violations if v.is_error]
            if not errors:
                return report, record(name, side, None)
            first = first or errors[0]
    return None, record(None, None, f"no better orientation is feasible for the motion gate: {first}")


def approach_only(plan: Plan) -> Plan:
    """``plan`` with only its approach of the target left (what an aim re-screens)."""
    rest = tuple(a for a in plan.actions if a.primitive == "approach" and a.object_id == plan.target_id)
    return dataclasses.replace(plan, actions=rest[-1:]) if rest else plan


__all__ = ["AIMS", "Aim", "aim_approach", "approach_only", "orientation_names"]
