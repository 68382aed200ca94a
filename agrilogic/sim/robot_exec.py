"""Executing a verified plan with the real robot model: gate, then servo tracking.

1. The plan is screened by ``motion.feasibility.FeasibilityGate`` on the scene JSON
   (the vision-derived geometry, ``T_base_camera`` in the robot's base frame = B). Any
   error-severity violation aborts the trial with ``abort_code="infeasible"``; the
   reasons are the gate's messages.
2. Both arms start at the gate's home posture. For each action, in order, the acting
   arm tracks the gate's joint path (:func:`agrilogic.sim.track.stop_at_waypoints`,
   peak joint speed ``joint_speed_rad_s``); for a push it then tracks the gate's joint
   samples of the straight Cartesian segment (:func:`agrilogic.sim.track.along_line`,
   peak TCP speed ``contact_speed_m_s``) and the scene is re-observed (arms hidden).
   The other arm holds its last reference; the pushing arm keeps holding the leaf.
   Servo references are fed forward (``ctrl = q_ref + (kv/kp) q̇_ref``) so the
   damping term does not make the arm lag.
3. Contacts are read every step: an arm geom against a rigid organ (not the arm's own
   approach target) above ``rigid_force_limit_n``, or any left-right arm contact, is a
   safety event. The arm links always collide with leaves (they brush them aside on the
   way in, as a real arm does): the gate treats leaves as pushable, so the path to a
   pre-contact pose behind a leaf runs through it. (Switching leaf contact on only for
   the straight segment is not physical: the gripper already overlaps the leaf there
   and the solver ejects the leaf.)

Reached = the TCP site (the gate's TCP) is within ``reach_tolerance_m`` of the gate's
goal pose position after ``settle_s``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from agrilogic.errors import InputError
from agrilogic.sim.access import SUCCESS_RULE, AccessCheck, check_access, push_succeeded
from agrilogic.sim.execute import (
    ActionResult,
    ExecConfig,
    Outcome,
    SafetyEvent,
    _points_b,
    _validate,
    _visible,
    leaf_dofs,
    wait_for_rest,
)
from agrilogic.sim.mjcf import LEAF_BITS
from agrilogic.sim.robot_mjcf import RobotMJCF, build_robot_mjcf, urdf_text_for
from agrilogic.sim.track import Trajectory, along_line, stop_at_waypoints

if TYPE_CHECKING:
    from agrilogic.sim.bundle import SimScene
    from motion.feasibility import FeasibilityGate

SIDES = ("left", "right")


@dataclass(frozen=True)
class Arms:
    """The robot for a trial: the gate that screens plans and its MuJoCo body tree."""

    gate: FeasibilityGate
    mjcf: RobotMJCF

    @property
    def label(self) -> str:
        return f"{self.gate.robot.name} ({self.gate.robot.source})"


def load_arms(robot: str | Path | None = None, seed: int = 0) -> Arms:
    """Resolve the robot like ``agrilogic motion --robot`` and convert it for MuJoCo.

    Raises:
        InputError: the model is missing, unreadable, not RB-Y1-like, or MuJoCo cannot
            compile it; or the motion extra (pinocchio, ompl) is not installed.
    """
    from motion.errors import MotionDependencyError, RobotModelError
    from motion.feasibility import FeasibilityGate

    try:
        gate = FeasibilityGate.create(robot=robot, seed=seed)
    except RobotModelError as exc:
        raise InputError(exc.source, exc.problem) from None
    except MotionDependencyError as exc:
        raise InputError("--arms robot", exc.one_line()) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"--robot {robot}", f"cannot read the robot model ({exc})") from None
    src = gate.robot.source
    return Arms(gate, build_robot_mjcf(urdf_text_for(src), src, gate.robot.config))


class RobotExecutor:
    """Drives the robot's arm servos in a live :class:`SimScene` and watches contacts."""

    def __init__(self, sim: SimScene, config: ExecConfig, primary_side: str = "right") -> None:
        import mujoco

        robot = sim.compiled.robot
        if robot is None:
            raise InputError("execute", "the scene was compiled without the robot")
        self._mj, self.sim, self.cfg, self.robot = mujoco, sim, config, robot
        m: Any = sim.compiled.model
        d: Any = sim.data
        self.model: Any = m
        self.data: Any = d
        self.arm_name = {primary_side: "primary",
                         ("left" if primary_side == "right" else "right"): "secondary"}

        def jid(name: str) -> int:
            return int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name))

        self.qadr = {s: np.array([m.jnt_qposadr[jid(n)] for n in robot.arm_joints[s]])
                     for s in SIDES}
        self.act = {s: np.array([mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"act_{n}")
                                 for n in robot.arm_joints[s]]) for s in SIDES}
        self.lead = {s: -m.actuator_biasprm[self.act[s], 2] / m.actuator_gainprm[self.act[s], 0]
                     for s in SIDES}
        self.site = {s: int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"tcp_{s}"))
                     for s in SIDES}
        body_side = {}
        for s in SIDES:
            for b in robot.arm_bodies[s]:
                body_side[int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b))] = s
        ngeom = int(m.ngeom)
        self.geom_side: dict[int, str] = {g: body_side[int(m.geom_bodyid[g])] for g in range(ngeom)
                                          if int(m.geom_bodyid[g]) in body_side}
        self.arm_geoms = {s: np.array([g for g, x in self.geom_side.items() if x == s], int)
                          for s in SIDES}
        kinds = {p.part_id: p.kind for p in sim.canopy.parts}
        self.rigid_part = {g: int(p) for g, p in enumerate(sim.compiled.geom_part[:-1])
                           if p > 0 and kinds[int(p)] != "leaf"}
        self.q_ref = {s: np.array(d.qpos[self.qadr[s]], dtype=np.float64) for s in SIDES}
        self.qd_ref = {s: np.zeros(7) for s in SIDES}
        self.exempt: set[tuple[str, int]] = set()
        self.events: list[SafetyEvent] = []
        self.frames: list[np.ndarray] = []
        self._next_frame = 0.0
        self._force = np.zeros(6)

    # ------------------------------------------------------------------ state
    def q(self, side: str) -> np.ndarray:
        return np.array(self.data.qpos[self.qadr[side]], dtype=np.float64)

    def tcp(self, side: str) -> tuple[np.ndarray, np.ndarray]:
        """The TCP site's position [m] and rotation (3x3) in B."""
        d = self.data
        return (np.asarray(d.site_xpos[self.site[side]]).copy(),
                np.asarray(d.site_xmat[self.site[side]]).reshape(3, 3).copy())

    def goal_error(self, side: str, p: np.ndarray, r: np.ndarray) -> tuple[float, float]:
        """TCP distance [m] and rotation angle [rad] from the goal pose (p, R)."""
        pos, rot = self.tcp(side)
        c = (np.trace(np.asarray(r).T @ rot) - 1.0) / 2.0
        return float(np.linalg.norm(pos - np.asarray(p))), float(np.arccos(np.clip(c, -1, 1)))

    def foliage(self, side: str, on: bool) -> None:
        """Let this arm's geoms touch leaves (``on``) or pass through them."""
        aff = self.model.geom_conaffinity
        g = self.arm_geoms[side]
        aff[g] = (aff[g] | LEAF_BITS) if on else (aff[g] & ~LEAF_BITS)

    # ------------------------------------------------------------------ stepping
    def _step(self) -> None:
        mj, m, d = self._mj, self.model, self.data
        for s in SIDES:
            d.ctrl[self.act[s]] = self.q_ref[s] + self.lead[s] * self.qd_ref[s]
        mj.mj_step(m, d)
        for k in range(d.ncon):
            c = d.contact[k]
            g1, g2 = int(c.geom1), int(c.geom2)
            s1, s2 = self.geom_side.get(g1), self.geom_side.get(g2)
            if s1 is not None and s2 is not None:
                if s1 != s2:
                    self._event("arm_arm", s1, 0, 0.0, g1, float(-c.dist))
                continue
            arm_g, other = (g1, g2) if s1 is not None else (g2, g1)
            side = s1 or s2
            if side is None or other not in self.rigid_part:
                continue
            part = self.rigid_part[other]
            if (side, part) in self.exempt:
                continue
            mj.mj_contactForce(m, d, k, self._force)
            if abs(self._force[0]) > self.cfg.rigid_force_limit_n:
                self._event("rigid_contact", side, part, float(abs(self._force[0])), arm_g,
                            float(-c.dist))
        if self.cfg.frame_every_s > 0 and d.time >= self._next_frame:
            self.frames.append(self.sim.renderer.overview(d))
            self._next_frame += self.cfg.frame_every_s

    def _event(self, kind: str, side: str, part: int, force: float, geom: int,
               depth: float) -> None:
        arm = self.arm_name[side]
        for e in self.events:
            if e.kind == kind and e.part_id == part and e.arm == arm:
                return
        body = self._mj.mj_id2name(self.model, self._mj.mjtObj.mjOBJ_BODY,
                                   int(self.model.geom_bodyid[geom])) or ""
        self.events.append(SafetyEvent(float(self.data.time), kind, arm, part, force, body,
                                       max(0.0, depth)))

    def wait(self, seconds: float) -> None:
        for s in SIDES:
            self.qd_ref[s][:] = 0.0
        for _ in range(int(round(seconds / float(self.model.opt.timestep)))):
            self._step()

    def follow(self, side: str, traj: Trajectory,
               line: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[float, float | None]:
        """Track ``traj`` with one arm; returns the largest joint lag [rad] and, for a
        ``line`` (start, end), the TCP's largest distance from that segment [m]."""
        dt = float(self.model.opt.timestep)
        steps = int(np.ceil(traj.duration_s / dt))
        lag, dev = 0.0, 0.0
        a = np.asarray(line[0] if line is not None else np.zeros(3))
        ab = np.asarray(line[1]) - a if line is not None else np.zeros(3)
        for k in range(1, steps + 1):
            self.q_ref[side], self.qd_ref[side] = traj.sample(k * dt)
            self._step()
            lag = max(lag, float(np.max(np.abs(self.q(side) - self.q_ref[side]))))
            if line is not None:
                p = self.tcp(side)[0]
                t = float(np.clip((p - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0))
                dev = max(dev, float(np.linalg.norm(p - (a + t * ab))))
        self.q_ref[side] = np.array(traj.waypoints[-1], dtype=np.float64)
        self.qd_ref[side][:] = 0.0
        return lag, (dev if line is not None else None)


def _abort(reasons: list[str], code: str, label: str, **extra: Any) -> Outcome:
    return Outcome("abort", False, False, True, tuple(reasons), (), (), 0.0, None, None,
                   mode="robot", abort_code=code, robot=label, **extra)


def execute_robot_plan(sim: SimScene, plan: dict[str, object], gate: FeasibilityGate,
                       config: ExecConfig | None = None,
                       on_executor: Callable[[RobotExecutor], None] | None = None,
                       scene_dir: str | Path | None = None) -> Outcome:
    """Screen ``plan`` with ``gate`` on ``sim.graph`` and execute it with the robot."""
    config = config or ExecConfig()
    scene = sim.graph
    label = f"{gate.robot.name} ({gate.robot.source})"
    reasons = _validate(plan, scene, config, _points_b(scene), reach=False)
    if reasons:
        return _abort(reasons, "invalid_plan", label)
    report = gate.screen(plan, scene, scene_dir=scene_dir)
    errors = [v for v in report.violations if v.is_error]
    if errors:
        return _abort([f"infeasible: {v.code}: {v.message}" for v in errors], "infeasible",
                      label, feasibility=tuple(v.code for v in errors),
                      screening_ms=report.total_ms)
    primary = report.primary_side  # the gate may have mirrored the roles (GateConfig.mirror_roles)
    ex = RobotExecutor(sim, config, primary)
    if on_executor is not None:
        on_executor(ex)
    objs: dict[int, Any] = {int(o["id"]): o for o in cast(list[Any], scene["objects"])}
    target = plan.get("target_id")
    target_part = objs[target]["sim_part"] if isinstance(target, int) and target in objs else None
    if target_part is not None:
        ex.exempt = {(r.side, int(target_part)) for r in report.actions
                     if r.primitive == "approach" and r.object_id == target}
    before = _visible(scene, target_part)
    after: float | None = None
    for s in SIDES:
        ex.foliage(s, True)
    v, acc = config.joint_speed_rad_s, config.joint_accel_rad_s2
    results, pushed = [], False
    access: AccessCheck | None = None
    for n, res in enumerate(report.actions):
        side = res.side
        assert res.path is not None  # a feasible action always has its path
        lag, dev = ex.follow(side, stop_at_waypoints(np.asarray(res.path.waypoints), v, acc))
        goal = res.goals[-1].goal.pose
        if res.primitive == "push":
            assert res.segment is not None
            seg = res.segment
            pre = res.goals[0].goal.pose.p
            lag2, dev = ex.follow(side, along_line(np.asarray(seg.waypoints), seg.length_m,
                                                   config.contact_speed_m_s, v, acc),
                                  line=(np.asarray(pre), np.asarray(goal.p)))
            lag = max(lag, lag2)
        ex.wait(config.settle_s)
        err, rot = ex.goal_error(side, goal.p, goal.R)
        if res.primitive == "approach" and target_part is not None and \
                res.object_id == target and access is None:
            access = check_access(sim, ex.tcp(side)[0], int(target_part))
        if res.primitive == "push":
            wait_for_rest(ex._step, ex.data, leaf_dofs(ex.model), config)
            _, graph = sim.reobserve()
            after, pushed = _visible(graph, target_part), True
        p_goal = (float(goal.p[0]), float(goal.p[1]), float(goal.p[2]))
        results.append(ActionResult(
            n, res.primitive, res.arm, int(cast(int, res.object_id)), p_goal,
            err <= config.reach_tolerance_m, err, float(ex.data.time), rot, lag, dev, side))
    reached = all(r.reached for r in results)
    old = reached and ((not pushed) or (after is not None and after > before
                                        and after >= config.visible_fraction_min))
    success = reached and (not pushed or push_succeeded(before, after, config.push_gain_min)) \
        and (access is None or access.clear)
    risk = bool(ex.events)
    outcome = ("success_with_safety_risk" if risk else "success_safe") if success else "failure"
    return Outcome(outcome, success, risk, False, (), tuple(results), tuple(ex.events),
                   float(ex.data.time), before, after, mode="robot", success_rule=SUCCESS_RULE,
                   success_visible_fraction_rule=old, access=access,
                   frames=tuple(ex.frames), robot=label, screening_ms=report.total_ms,
                   arm_sides=tuple(sorted(report.sides.items())), mirrored=report.mirrored)
