"""Joint-space motion planning with OMPL (RRTConnect) and Cartesian push segments.

Planning happens in the 7-D joint space of one arm; the other arm stays where it is and
takes part in the collision checks. RRTConnect is seeded (``ompl.util.RNG.setSeed``) and
time-bounded; the solution is simplified, then re-checked densely (no joint moves more
than ``dense_step_rad`` between checked samples). When the straight joint-space segment
from start to goal already passes that dense check, it is returned without calling OMPL
(``direct_first``; RRTConnect would connect the two trees in its first extension anyway).
Push segments are straight TCP lines: every pose on the line is solved by IK, seeded with
the previous solution.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from motion.camera import FloatArray, frozen_array
from motion.collision import Checker
from motion.errors import PlanningFailure
from motion.ik import IKConfig, build_ik, solve_ik
from motion.primitives import Pose
from motion.robot import RobotModel


@dataclass(frozen=True)
class PlanningConfig:
    """Planner settings: times [s], joint steps [rad]."""

    time_limit_s: float = 1.0
    resolution_rad: float = 0.05  # OMPL's motion-validation step (coarse; re-checked densely)
    dense_step_rad: float = 0.01  # the re-check step after simplification
    direct_first: bool = True  # try the straight joint-space segment before RRTConnect
    attempts: int = 2
    max_jump_rad: float = 0.35  # largest joint change between push-segment samples


@dataclass(frozen=True)
class JointPath:
    """A collision-free joint path of one arm: (n, 7) waypoints [rad] and its measures."""

    side: str
    waypoints: FloatArray
    length_rad: float
    dense_checks: int
    planning_time_s: float
    planner: str = "RRTConnect"  # or "direct": the straight segment was already free

    @property
    def q_end(self) -> FloatArray:
        return frozen_array(self.waypoints[-1])


def densify(waypoints: FloatArray, step_rad: float) -> FloatArray:
    """Linear interpolation so that no joint moves more than ``step_rad`` per sample."""
    wp = np.asarray(waypoints)
    out = [wp[0]]
    for a, b in zip(wp[:-1], wp[1:], strict=True):
        n = max(1, int(np.ceil(float(np.max(np.abs(b - a))) / step_rad)))
        out.extend(a + (b - a) * (k / n) for k in range(1, n + 1))
    return np.array(out)


def path_length(waypoints: FloatArray) -> float:
    """Euclidean joint-space length of a polyline [rad]."""
    wp = np.asarray(waypoints)
    return float(np.sum(np.linalg.norm(np.diff(wp, axis=0), axis=1))) if len(wp) > 1 else 0.0


def first_collision(checker: Checker, q_base: FloatArray, side_slice: slice,
                    samples: FloatArray) -> int | None:
    """Index of the first arm configuration in ``samples`` that is not free, or None."""
    q = np.array(q_base)
    for i, qa in enumerate(samples):
        q[side_slice] = qa
        if not checker.is_free(q):
            return i
    return None


def plan_joint_path(robot: RobotModel, checker: Checker, side: str, q_start: FloatArray,
                    q_goal: FloatArray, seed: int = 0,
                    config: PlanningConfig | None = None) -> JointPath:
    """Plan ``side``'s arm from q_start to q_goal (both 14-DoF [rad]) with RRTConnect.

    Raises:
        PlanningFailure: start or goal in collision, no solution in time, or every
            simplified solution failed the dense re-check.
    """
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou

    cfg = config or PlanningConfig()
    arm = robot.arm(side)
    sl = arm.q_slice
    t0 = time.perf_counter()
    if not checker.is_free(np.asarray(q_start)):
        raise PlanningFailure("start_in_collision", 0.0)
    if not checker.is_free(np.asarray(q_goal)):
        raise PlanningFailure("goal_in_collision", 0.0)
    start_arm, goal_arm = np.asarray(q_start)[sl], np.asarray(q_goal)[sl]
    if cfg.direct_first:
        direct = np.array([start_arm, goal_arm])
        dense = densify(direct, cfg.dense_step_rad)
        if first_collision(checker, q_start, sl, dense) is None:
            return JointPath(side, frozen_array(direct), path_length(direct), len(dense),
                             time.perf_counter() - t0, "direct")
    lo = np.asarray(robot.model.lowerPositionLimit)[sl]
    hi = np.asarray(robot.model.upperPositionLimit)[sl]
    q_buf = np.array(q_start, dtype=np.float64)
    idx = range(7)

    def valid(state: object) -> bool:
        q_buf[sl] = [state[i] for i in idx]  # type: ignore[index]
        return checker.is_free(q_buf)

    previous = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    reason = "timeout"
    try:
        for attempt in range(cfg.attempts):
            ou.RNG.setSeed(int(seed) * 7919 + attempt + 1)
            space = ob.RealVectorStateSpace(7)
            bounds = ob.RealVectorBounds(7)
            for i in idx:
                bounds.setLow(i, float(lo[i]))
                bounds.setHigh(i, float(hi[i]))
            space.setBounds(bounds)
            setup = og.SimpleSetup(space)
            setup.setStateValidityChecker(valid)
            si = setup.getSpaceInformation()
            si.setStateValidityCheckingResolution(cfg.resolution_rad / space.getMaximumExtent())
            s, g = space.allocState(), space.allocState()
            for i in idx:
                s[i], g[i] = float(start_arm[i]), float(goal_arm[i])
            setup.setStartAndGoalStates(s, g)
            setup.setPlanner(og.RRTConnect(si))
            remaining = cfg.time_limit_s - (time.perf_counter() - t0)
            if remaining <= 0 or not setup.solve(remaining) or not setup.haveExactSolutionPath():
                reason = "timeout"
                break
            path = setup.getSolutionPath()
            # simplifyMax runs to a fixed point with the seeded RNG: the same seed gives
            # the same path however loaded the machine is (a time-bounded simplify does not).
            og.PathSimplifier(si).simplifyMax(path)
            wp = np.array([[path.getState(k)[i] for i in idx]
                           for k in range(path.getStateCount())])
            del path, setup, si, s, g, space, bounds
            wp[0], wp[-1] = start_arm, goal_arm
            dense = densify(wp, cfg.dense_step_rad)
            if first_collision(checker, q_start, sl, dense) is None:
                return JointPath(side, frozen_array(wp), path_length(wp), len(dense),
                                 time.perf_counter() - t0, "RRTConnect")
            reason = "dense_recheck"
    finally:
        ou.setLogLevel(previous)
    raise PlanningFailure(reason, time.perf_counter() - t0)


@dataclass(frozen=True)
class CartesianPath:
    """A straight TCP segment solved pose by pose: (n, 7) arm configurations [rad]."""

    side: str
    waypoints: FloatArray
    length_m: float


def cartesian_segment(robot: RobotModel, checker: Checker, side: str, q_start: FloatArray,
                      poses: Sequence[Pose], ik_config: IKConfig | None = None,
                      config: PlanningConfig | None = None) -> CartesianPath:
    """Follow ``poses`` (a straight TCP line) from q_start; every sample must be free.

    Raises:
        IKFailure: a pose on the line has no IK solution near the previous one.
        PlanningFailure: ``discontinuous`` (a joint jumps more than ``max_jump_rad``)
            or ``collision`` (a configuration on the segment is not free; see
            ``q_blocked``).
    """
    cfg = config or PlanningConfig()
    ikc = ik_config or IKConfig(restarts=0)
    sl = robot.arm(side).q_slice
    q = np.array(q_start)
    out = [q[sl].copy()]
    for pose in poses[1:]:
        sol = solve_ik(robot, build_ik(side, pose, q, 0, ikc))
        if float(np.max(np.abs(sol.q[sl] - q[sl]))) > cfg.max_jump_rad:
            raise PlanningFailure("discontinuous", 0.0)
        dense = densify(np.array([q[sl], sol.q[sl]]), cfg.dense_step_rad)
        bad = first_collision(checker, q, sl, dense)
        if bad is not None:
            blocked = np.array(q)
            blocked[sl] = dense[bad]
            raise PlanningFailure("collision", 0.0, q_blocked=frozen_array(blocked))
        q = np.array(sol.q)
        out.append(q[sl].copy())
    length = float(np.linalg.norm(poses[-1].p - poses[0].p))
    return CartesianPath(side, frozen_array(np.array(out)), length)

