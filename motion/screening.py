"""Screening one action: goals (Eqs. 26-28) → IK (Eq. 29) → collision → OMPL path.

Each failure becomes one ``feasibility`` violation whose message names the step, the
arm, the object and the reason, so a language model (or the ASP re-planner) can repair
the plan. Objects that cannot be placed give ``bad_depth``/``bad_camera``.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass, field, replace
from functools import partial
from typing import Any

import numpy as np

from agrilogic.violation import Violation
from motion.camera import FloatArray, frozen_array
from motion.collision import Checker, CollisionWorld, Contact
from motion.errors import IKFailure, PlanningFailure
from motion.ik import IKConfig, build_ik, solve_ik
from motion.planning import CartesianPath, JointPath, PlanningConfig, plan_joint_path
from motion.primitives import Goal, approach_goal
from motion.robot import RobotModel
from motion.scene3d import ObjectGeometry, SceneGeometry
from motion.tilt import leaves_crossed, orientation_named, tilted_orientations


@dataclass(frozen=True)
class GoalResult:
    """One goal pose and the arm configuration that reaches it (None if none does) [rad]."""

    label: str
    goal: Goal
    q_arm_rad: FloatArray | None


@dataclass(frozen=True)
class ActionResult:
    """The screening result of one plan action (1-based ``step``)."""

    step: int
    primitive: str
    arm: str
    side: str
    object_id: int | None
    goals: tuple[GoalResult, ...] = ()
    path: JointPath | None = None
    segment: CartesianPath | None = None
    violations: tuple[Violation, ...] = ()
    timings_ms: tuple[tuple[str, float], ...] = ()
    push_candidate: str | None = None  # push: the direction kept (motion/clearing.py)
    push_candidates_tried: int = 0  # push: directions screened before one passed (or all)
    predicted_clearance: float | None = None  # push: the kept direction's estimate (0..1)
    push_length_m: float | None = None  # push: the straight segment's length [m]
    hold_axis_m: float | None = None  # push: hold TCP's distance from the approach axis [m]
    orientation: str | None = None  # the tool orientation kept: camera, tilt15_below ... (tilt.py)
    orientations_tried: int = 0  # approach: orientations screened before one passed (or all)

    @property
    def feasible(self) -> bool:
        return not any(v.is_error for v in self.violations)


@dataclass
class Context:
    """Everything the steps of one plan share; ``q`` is the robot state as steps advance."""

    robot: RobotModel
    scene: SceneGeometry
    world: CollisionWorld
    R_ee_base: FloatArray  # noqa: N815 - the paper's R_EE^B
    q: FloatArray
    seed: int
    ik: IKConfig
    planning: PlanningConfig
    shoulder_base: dict[str, FloatArray] = field(default_factory=dict)
    push_direction: str = "clearing"  # clearing | paper (Eq. 27), motion/clearing.py
    sweep_from_view_ray: bool = True  # clearing: start on the target's view ray (clearing.py)
    avoid_pushed_leaf: bool = True  # clearing: go around the pushed leaf to an edge start
    tool_tilts_deg: tuple[float, ...] = ()  # tool tilts tried after R_EE^B fails (tilt.py)
    # when given, the approach orientations screened, in this order (MotionGateConfig.approach_orientations)
    approach_orientations: tuple[str, ...] = ()
    pushed: set[int] = field(default_factory=set)  # leaves pushed aside by earlier steps
    timings: dict[str, float] = field(default_factory=dict)
    # push step -> index of the first direction to screen (0-based); the gate sets it when a
    # later step failed after a push, to try that push's next feasible direction
    push_start: dict[int, int] = field(default_factory=dict)
    # (object id, candidate name) pushes executed before (MotionGateConfig.tried_pushes): screened last
    tried_pushes: frozenset[tuple[int, str]] = frozenset()


def violation(code: str, message: str, step: int | None, objects: tuple[int, ...], rule: str,
              detail: str | None = None, **extra: Any) -> Violation:
    """A feasibility error in the shape every check speaks (agrilogic.violation)."""
    return Violation("feasibility", "error", code, message, tuple(objects), rule, step, detail,
                     tuple(sorted(extra.items())))


def who(step: int, primitive: str, arm: str, side: str) -> str:
    return f"step {step} ({primitive}, {arm} arm = {side})"


def object_label(ctx: Context, object_id: int) -> str:
    return f"{ctx.scene.classes().get(object_id, 'object')} {object_id}"


def locate(ctx: Context, object_id: int, step: int, head: str, role: str
           ) -> ObjectGeometry | Violation:
    """The object's 3-D geometry, or the violation saying why it has none."""
    obj = ctx.scene.get(object_id)
    if obj is not None:
        return obj
    problem = ctx.scene.problem(object_id)
    if problem is None:
        return violation("unknown_object", f"{head}: the {role} {object_id} is not in the scene",
                         step, (object_id,), "motion/scene3d.py:reconstruct")
    return violation(problem.code, f"{head}: the {role} {problem.cls} {object_id} cannot be "
                     f"placed in 3-D because {problem.reason}; its position is unknown",
                     step, (object_id,), "motion/scene3d.py:reconstruct", problem.reason)


def contact_violation(ctx: Context, contacts: tuple[Contact, ...], step: int, head: str,
                      where: str, objects: tuple[int, ...], rule: str) -> Violation:
    """collision_rigid (naming the structure) or self_collision, from the first contact."""
    if not contacts:
        return violation("no_path", f"{head}: {where} is blocked", step, objects, rule)
    c = contacts[0]
    link = c.robot_shape.split("/")[0]
    if c.object_id is not None and c.object_id in ctx.world.flexible_ids:
        return violation(
            "no_path", f"{head}: {where}, {link} would go through {c.other}, the leaf it is "
            f"about to push (the path to a start beside the leaf goes around it)", step,
            tuple(dict.fromkeys((*objects, c.object_id))), rule, f"{link} x {c.other}")
    if c.object_id is not None:
        return violation(
            "collision_rigid", f"{head}: {where}, {link} would touch {c.other}, which is rigid "
            f"(safety margin included); avoid or clear {c.other}, or choose another target",
            step, tuple(dict.fromkeys((*objects, c.object_id))), rule,
            f"{link} x {c.other}", obstacle_id=c.object_id)
    other = c.other.split("/")[0]
    return violation("self_collision", f"{head}: {where}, the robot would collide with itself "
                     f"({link} x {other})", step, objects, rule, f"{link} x {other}")


def reach(ctx: Context, goal: Goal, side: str, checker: Checker, step: int, head: str,
          what: str, objects: tuple[int, ...], attempt_seed: int) -> FloatArray | Violation:
    """Workspace check, then IK (Eq. 29) accepting only collision-free solutions."""
    arm = ctx.robot.arm(side)
    dist = float(np.linalg.norm(goal.pose.p - ctx.shoulder_base[side]))
    if dist > arm.reach_m:
        return violation(
            "out_of_workspace", f"{head}: {what} is {dist:.2f} m from the {side} shoulder, beyond "
            f"the arm's {arm.reach_m:.2f} m reach; the target cannot be reached from here",
            step, objects, "motion/screening.py:reach", f"{dist:.3f} m > {arm.reach_m:.3f} m")
    t0 = time.perf_counter()
    try:
        sol = solve_ik(ctx.robot, build_ik(side, goal.pose, ctx.q, attempt_seed, ctx.ik),
                       accept=checker.is_free)
    except IKFailure as exc:
        if exc.reason == "rejected":
            return contact_violation(ctx, checker.contacts(np.asarray(exc.q_rejected)), step,
                                     head, f"at {what}", objects, "motion/ik.py:solve_ik")
        if exc.reason == "joint_limits":
            limits = "; ".join(f"{lv.joint} at {lv.value_rad:.2f} rad, limits "
                               f"[{lv.lower_rad:.2f}, {lv.upper_rad:.2f}]" for lv in exc.limits)
            return violation("joint_limits", f"{head}: {what} needs joints outside their "
                             f"limits ({limits})", step, objects, "motion/ik.py:solve_ik", limits)
        return violation(
            "ik_unreachable", f"{head}: no inverse-kinematics solution puts the {side} tool at "
            f"{what} with the camera-facing orientation (best residual "
            f"{exc.position_error_m * 1000:.0f} mm, {exc.rotation_error_rad:.2f} rad)",
            step, objects, "motion/ik.py:solve_ik")
    finally:
        ctx.timings["ik_ms"] = ctx.timings.get("ik_ms", 0.0) + (time.perf_counter() - t0) * 1e3
    return sol.q


def move(ctx: Context, q_goal: FloatArray, side: str, checker: Checker, step: int, head: str,
         what: str, objects: tuple[int, ...]) -> JointPath | Violation:
    """OMPL path from the current state to q_goal (the same validity checker as IK)."""
    t0 = time.perf_counter()
    try:
        return plan_joint_path(ctx.robot, checker, side, ctx.q, q_goal,
                               ctx.seed * 1009 + step, ctx.planning)
    except PlanningFailure as exc:
        if exc.reason == "start_in_collision":
            return contact_violation(ctx, checker.contacts(ctx.q), step, head,
                                     "at the start configuration", objects,
                                     "motion/planning.py:plan_joint_path")
        return violation(
            "no_path", f"{head}: no collision-free path moves the {side} arm from its current "
            f"pose to {what} ({exc.reason}, RRTConnect, {ctx.planning.time_limit_s:.1f} s limit)",
            step, objects, "motion/planning.py:plan_joint_path", exc.reason)
    finally:
        ctx.timings["plan_ms"] = ctx.timings.get("plan_ms", 0.0) + (time.perf_counter() - t0) * 1e3


def full_q(ctx: Context, side: str, q_arm: FloatArray) -> FloatArray:
    q = np.array(ctx.q)
    q[ctx.robot.arm(side).q_slice] = q_arm
    return frozen_array(q)


def approach_goals(R_ee_base: FloatArray, p_tar_base: FloatArray, delta_app_m: float,  # noqa: N803
                   names: tuple[str, ...]) -> tuple[tuple[str, Goal], ...]:
    """Eq. (26)'s approach pose for each named tool orientation (motion/tilt.py), in order."""
    return tuple((n, approach_goal(p_tar_base, orientation_named(R_ee_base, n), delta_app_m)) for n in names)


def screen_approach(ctx: Context, step: int, arm: str, side: str, object_id: int,
                    delta_app_m: float) -> ActionResult:
    """Approach (Eq. 26): IK for X_app, then an OMPL path there. The approaching arm may
    touch its own target (it is about to grasp it); everything else rigid is an obstacle.

    The camera-facing orientation R_EE^B is screened first (Eq. 26 as written); when it
    fails and ``ctx.tool_tilts_deg`` is set, the tilted orientations of
    :func:`motion.tilt.tilted_orientations` follow, and the first feasible one is kept
    (``orientation``). Without one, the camera-facing failure is the one reported."""
    head = who(step, "approach", arm, side)
    base = partial(ActionResult, step, "approach", arm, side, object_id)
    obj = locate(ctx, object_id, step, head, "target")
    if isinstance(obj, Violation):
        return base(violations=(obj,))
    what = f"the approach pose {delta_app_m:.2f} m in front of {object_label(ctx, object_id)}"
    checker = ctx.world.checker({(side, object_id)})
    sl = ctx.robot.arm(side).q_slice
    first: ActionResult | None = None

    def candidates() -> Iterator[tuple[str, Goal]]:
        """The camera-facing goal, then (only once it has failed) the tilts that look
        through no more leaves than it does, fewest first (tilt.py; stable: smaller first);
        or exactly ``ctx.approach_orientations``, in their order."""
        if ctx.approach_orientations:
            yield from approach_goals(ctx.R_ee_base, obj.p_base, delta_app_m, ctx.approach_orientations)
            return
        goals = [(name, approach_goal(obj.p_base, rot, delta_app_m))
                 for name, rot in tilted_orientations(ctx.R_ee_base, ctx.tool_tilts_deg)]
        yield goals[0]
        crossed = [leaves_crossed(ctx.scene, g.pose.p, obj.p_base, ctx.pushed | {object_id},
                                  obj.half_width_m) for _, g in goals]
        yield from (goals[i] for n, i in sorted((n, i) for i, n in enumerate(crossed)
                                                 if i > 0 and n <= crossed[0]))

    k = 0
    for k, (name, goal) in enumerate(candidates(), start=1):
        q = reach(ctx, goal, side, checker, step, head, what, (object_id,), ctx.seed * 1009 + step)
        if isinstance(q, Violation):
            failed = base(goals=(GoalResult(goal.label, goal, None),), violations=(q,))
            first = first or failed
            continue
        goals = (GoalResult(goal.label, goal, frozen_array(q[sl])),)
        path = move(ctx, q, side, checker, step, head, what, (object_id,))
        if isinstance(path, Violation):
            first = first or base(goals=goals, violations=(path,))
            continue
        ctx.q = frozen_array(q)
        return base(goals=goals, path=path, orientation=name, orientations_tried=k)
    assert first is not None
    return replace(first, orientations_tried=k)
