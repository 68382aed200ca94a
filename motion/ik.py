"""Inverse kinematics of one arm: Eq. (29) by damped least squares with joint limits.

q* = argmin_q ||FK(q) ⊖ X^B||  s.t.  q_min <= q <= q_max, where ⊖ is the SE(3) log
error of the TCP frame (Pinocchio ``log6``). Each iteration takes a damped
least-squares step (Levenberg-Marquardt, step capped at ``max_step_rad``) and projects
q back into its bounds. Restarts from seeded random configurations make the result
deterministic for a given seed. :func:`build_ik` builds an inspectable problem;
:func:`solve_ik` solves it or raises :class:`~motion.errors.IKFailure`.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from motion.camera import FloatArray, frozen_array
from motion.errors import IKFailure, LimitViolation
from motion.primitives import Pose
from motion.robot import RobotModel


@dataclass(frozen=True)
class IKConfig:
    """Solver settings (tolerances in m and rad)."""

    tol_position_m: float = 5e-4
    tol_rotation_rad: float = 5e-3
    max_iterations: int = 60
    restarts: int = 8
    damping: float = 1e-4
    max_step_rad: float = 0.5


@dataclass(frozen=True)
class IKProblem:
    """One IK query: move ``side``'s TCP to ``goal`` starting from ``q_seed`` (14-DoF)."""

    side: str
    goal: Pose
    q_seed: FloatArray
    seed: int
    config: IKConfig


@dataclass(frozen=True)
class IKSolution:
    """A solution of Eq. (29): q [rad] (14-DoF, the other arm unchanged) and its residuals."""

    q: FloatArray
    position_error_m: float
    rotation_error_rad: float
    iterations: int
    attempt: int
    rejected: int


def build_ik(side: str, goal: Pose, q_seed: FloatArray, seed: int = 0,
             config: IKConfig | None = None) -> IKProblem:
    """Build the IK problem (nothing is solved here)."""
    return IKProblem(side, goal, frozen_array(q_seed), seed, config or IKConfig())


class _Solver:
    def __init__(self, robot: RobotModel, problem: IKProblem) -> None:
        import eigenpy
        import pinocchio as pin

        # eigenpy's Cholesky solves the 6x6 damped system ~5x faster than numpy.linalg.
        self.pin, self.llt, self.model = pin, eigenpy.LLT, robot.model
        self.data = robot.model.createData()
        arm = robot.arm(problem.side)
        self.joint_names = arm.joint_names
        self.sl, self.tcp = arm.q_slice, arm.tcp_frame
        self.lo = np.asarray(robot.model.lowerPositionLimit)[self.sl]
        self.hi = np.asarray(robot.model.upperPositionLimit)[self.sl]
        self.goal = pin.SE3(np.asarray(problem.goal.R), np.asarray(problem.goal.p))
        self.cfg = problem.config
        self.eye = problem.config.damping * np.eye(6)

    def run(self, q0: FloatArray, clamp: bool) -> tuple[FloatArray, float, float, int, bool]:
        pin, cfg, sl = self.pin, self.cfg, self.sl
        model, data, tcp = self.model, self.data, self.tcp
        q = np.array(q0, dtype=np.float64)
        ep = er = float("inf")
        tol_p2, tol_r2 = cfg.tol_position_m**2, cfg.tol_rotation_rad**2
        for it in range(cfg.max_iterations):
            # computeJointJacobians also runs the forward kinematics (data.oMi).
            pin.computeJointJacobians(model, data, q)
            pin.updateFramePlacement(model, data, tcp)
            i_m_d = data.oMf[tcp].actInv(self.goal)
            err = pin.log6(i_m_d).vector
            ep2, er2 = float(err[:3] @ err[:3]), float(err[3:] @ err[3:])
            ep, er = ep2**0.5, er2**0.5
            if ep2 < tol_p2 and er2 < tol_r2:
                return q, ep, er, it, True
            jac = pin.getFrameJacobian(model, data, tcp, pin.LOCAL)[:, sl]
            jac = pin.Jlog6(i_m_d.inverse()) @ jac
            q[sl] = self._step(q[sl], jac, err, clamp)
        return q, ep, er, cfg.max_iterations, False

    def _step(self, qa: FloatArray, jac: FloatArray, err: FloatArray, clamp: bool) -> FloatArray:
        """One damped least-squares step, capped at ``max_step_rad``. With ``clamp``, joints
        that would cross a bound are pinned to it and the step is recomputed without them
        (so the other joints compensate)."""
        cap = self.cfg.max_step_rad
        dq = jac.T @ self.llt(jac @ jac.T + self.eye).solve(err)
        norm = float(abs(dq).max())
        qn: FloatArray = qa + dq * (cap / norm) if norm > cap else qa + dq
        if not clamp:
            return qn
        lo, hi = self.lo, self.hi
        out = (qn < lo) | (qn > hi)
        if not out.any():
            return qn
        pinned = out
        for _ in range(2):
            # Pin the violators at their bound; zero their columns and step again.
            qa = np.where(pinned, np.minimum(np.maximum(qn, lo), hi), qa)
            jz = jac * ~pinned
            dq = jz.T @ self.llt(jz @ jz.T + self.eye).solve(err)
            norm = float(abs(dq).max())
            qn = qa + dq * (cap / norm) if norm > cap else qa + dq
            out = (qn < lo) | (qn > hi)
            if not out.any():
                return qn
            pinned = pinned | out
        clamped: FloatArray = np.minimum(np.maximum(qn, lo), hi)
        return clamped

    def seeds(self, problem: IKProblem) -> Iterator[FloatArray]:
        """The start configuration, then seeded uniform restarts of this arm."""
        yield np.array(problem.q_seed)
        rng = np.random.default_rng(problem.seed)
        for _ in range(problem.config.restarts):
            q = np.array(problem.q_seed)
            q[self.sl] = rng.uniform(self.lo, self.hi)
            yield q

    def limit_violations(self, q: FloatArray) -> tuple[LimitViolation, ...]:
        names = self.joint_names
        out = []
        for k, value in enumerate(np.asarray(q)[self.sl]):
            # An angle is fine if some 2π-equivalent lies within the bounds.
            cands = value + 2 * np.pi * np.arange(-2, 3)
            if not np.any((cands >= self.lo[k] - 1e-9) & (cands <= self.hi[k] + 1e-9)):
                wrapped = float((value + np.pi) % (2 * np.pi) - np.pi)
                out.append(LimitViolation(names[k], wrapped, float(self.lo[k]), float(self.hi[k])))
        return tuple(out)


def solve_ik(robot: RobotModel, problem: IKProblem,
             accept: Callable[[FloatArray], bool] | None = None) -> IKSolution:
    """Solve Eq. (29) for ``problem``; the first solution ``accept`` agrees to wins.

    Raises:
        IKFailure: ``unreachable``, ``joint_limits`` (with the offending joints) or
            ``rejected`` (solutions exist but ``accept`` refused all; ``q_rejected`` set).
    """
    solver = _Solver(robot, problem)
    best = (float("inf"), float("inf"))
    rejected: list[FloatArray] = []
    for attempt, q0 in enumerate(solver.seeds(problem)):
        q, ep, er, iters, ok = solver.run(q0, clamp=True)
        if not ok:
            best = min(best, (ep, er))
            continue
        if accept is not None and not accept(q):
            rejected.append(q)
            continue
        return IKSolution(frozen_array(q), ep, er, iters, attempt, len(rejected))
    if rejected:
        raise IKFailure("rejected", 0.0, 0.0, q_rejected=frozen_array(rejected[0]))
    # Diagnose: does a solution exist when the limits are ignored?
    for q0 in itertools.islice(solver.seeds(problem), 3):
        q, ep, er, _, ok = solver.run(q0, clamp=False)
        if ok:
            limits = solver.limit_violations(q)
            if limits:
                raise IKFailure("joint_limits", best[0], best[1], limits)
    raise IKFailure("unreachable", best[0], best[1])
