"""The closed loop's look after an approach (``--aim access``; agrilogic/sim/aim.py ranks and screens
the orientations, this module moves the arm and keeps the record; docs/sim.md).

The approach runs as the gate screened it: an approaching gripper often brushes aside a leaf that the
rays from its pose would meet (issue #26 measured an approach aimed before it by those rays turn a
success into a failure). :func:`aims_here` says whether the loop looks again after an approach;
:func:`approach_again` backs an approach that met a leaf out and runs it again, aimed anew.
"""

from __future__ import annotations

from functools import partial

import numpy as np

from agrilogic.plan import Plan
from agrilogic.scene import Scene
from agrilogic.sim.access import check_access
from agrilogic.sim.aim import aim_approach, approach_only
from agrilogic.sim.bundle import SimScene
from agrilogic.sim.executable import look_scene
from agrilogic.sim.loop_records import APPROACH_ATTEMPTS, LoopConfig, LoopResult
from agrilogic.sim.outcome import ExecConfig
from agrilogic.sim.plan_screen import PlanScreen
from agrilogic.sim.robot_servo import SIDES, RobotServo
from agrilogic.sim.track import stop_at_waypoints
from agrilogic.sim.withdraw import TracedPath
from motion.camera import FloatArray
from motion.primitives import Pose
from motion.screening import ActionResult as MotionActionResult


def q_now(gate: PlanScreen, ex: RobotServo) -> FloatArray:
    """The full joint vector [rad]: the model's home pose with each arm where it is now."""
    robot = gate.robot
    q = np.array(robot.q_home, dtype=np.float64)
    for s in SIDES:
        q[robot.arm(s).q_slice] = ex.q(s)
    return q


def aims_here(loop: LoopConfig, out: LoopResult, res: MotionActionResult, target: int | None,
              fruit: bool) -> bool:
    """Whether the loop looks again after this approach (``aim`` access, the simulator's look): the
    primary arm has approached its fruit, and its access is blocked by a leaf."""
    return (loop.protocol == "closed" and loop.aim == "access" and loop.look is None and fruit
            and res.primitive == "approach" and res.object_id == target
            and out.access is not None and not out.access.clear)


def approach_again(sim: SimScene, ex: RobotServo, gate: PlanScreen, plan: Plan, out: LoopResult,
                   res: MotionActionResult, seen: Scene, part: int, sides: tuple[str, ...], config: ExecConfig
                   ) -> tuple[MotionActionResult, Pose, float, float]:
    """The look after an approach whose access is blocked: the scene is rendered again and the
    approach re-screened, from the joints it started at, with an orientation not yet tried that sees
    the target through fewer leaf-blocked rays than this one met; where one is feasible the arm backs out
    along its own path and approaches again. At most :data:`APPROACH_ATTEMPTS` approaches in all.
    Returns the last approach, its goal pose and its errors (distance [m], angle [rad])."""
    side = res.side
    goal = res.goals[-1].goal.pose
    err, rot = ex.goal_error(side, goal.p, goal.R)
    tried = {res.orientation or "camera"}
    while out.access is not None and not out.access.clear and len(tried) < APPROACH_ATTEMPTS:
        assert res.path is not None  # an executed approach has its path
        seen = look_scene(sim.reobserve(seen.scene_id)[1])
        out.observations += 1
        q0 = q_now(gate, ex)
        q0[gate.robot.arm(side).q_slice] = np.asarray(res.path.waypoints[0])
        report, aim = aim_approach(gate, approach_only(plan), seen, q0, sides, res.orientation,
                                   out.access.leaf_blocked, partial(blocked_rays, sim, part),
                                   "after_approach",
                                   frozenset(tried))
        out.aims.append(aim)
        again = None if report is None else next(r for r in report.actions if r.primitive == "approach")
        if again is None or again.path is None:
            break
        t0 = float(ex.data.time)
        ex.follow(side, TracedPath(np.asarray(res.path.waypoints, dtype=np.float64)).reversed_trajectory(
            config.contact_speed_m_s, config.joint_speed_rad_s, config.joint_accel_rad_s2))
        if again.side != side:  # the other arm approaches now (agrilogic/sim/aim.py)
            set_roles(ex, again.side, part)
            side = again.side
        ex.follow(side, stop_at_waypoints(np.asarray(again.path.waypoints), config.joint_speed_rad_s,
                                          config.joint_accel_rad_s2))
        ex.wait(config.settle_s)
        tried.add(again.orientation or "camera")
        res, goal = again, again.goals[-1].goal.pose
        err, rot = ex.goal_error(side, goal.p, goal.R)
        out.access = check_access(sim, ex.tcp(side)[0], part)
        out.extra_time_s += float(ex.data.time) - t0
    return res, goal, err, rot


def free_sides(out: LoopResult, primary: str) -> tuple[str, ...]:
    """The arms an aimed approach may use: the primary, then the other where it holds no leaf (it
    pushed nothing, or withdrew)."""
    other = "left" if primary == "right" else "right"
    holding = {p.side for p in out.pushes} - set(out.withdrawn)
    return (primary,) if other in holding else (primary, other)


def set_roles(ex: RobotServo, primary: str, part: int) -> str:
    """``primary`` approaches the target part now (the executor's arm names and contact exemption)."""
    other = "left" if primary == "right" else "right"
    ex.arm_name = {primary: "primary", other: "secondary"}
    ex.exempt = {(primary, part)}
    return primary


def blocked_rays(sim: SimScene, part: int, p: np.ndarray) -> tuple[int, int]:
    """Access rays from ``p`` to the target part that meet a leaf first, and a rigid organ first."""
    acc = check_access(sim, p, part)
    return (0, 0) if acc is None else (acc.leaf_blocked, acc.rigid_blocked)
