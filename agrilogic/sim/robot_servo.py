"""The robot's arm servos in a live scene: tracking the gate's joint paths, watching contacts.

Servo references are fed forward (``ctrl = q_ref + (kv/kp) q̇_ref``) so the damping term does
not make the arm lag. Contacts are read every step: an arm geom against a rigid organ (not the
arm's own approach target, ``exempt``) above ``rigid_force_limit_n``, or any left-right arm
contact, is a safety event (:mod:`agrilogic.sim.robot_plan` runs the plan).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from agrilogic.errors import InputError
from agrilogic.sim.bundle import SimScene
from agrilogic.sim.collision_bits import LEAF_BITS
from agrilogic.sim.outcome import ExecConfig, SafetyEvent
from agrilogic.sim.track import Trajectory

if TYPE_CHECKING:
    import mujoco  # the sim extra: imported where the simulation runs

SIDES = ("left", "right")


class RobotServo:
    """Drives the robot's arm servos in a live :class:`SimScene` and watches contacts."""

    def __init__(self, sim: SimScene, config: ExecConfig, primary_side: str = "right") -> None:
        import mujoco

        robot = sim.compiled.robot
        if robot is None:
            raise InputError("execute", "the scene was compiled without the robot")
        self._mj, self.sim, self.cfg, self.robot = mujoco, sim, config, robot
        m: mujoco.MjModel = sim.compiled.model
        d: mujoco.MjData = sim.data
        self.model: mujoco.MjModel = m
        self.data: mujoco.MjData = d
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
        # (side, geoms): count the steps in which that arm touches those geoms (a pushed
        # occluder, agrilogic/sim/push_loop.py); touch_steps is the count since it was set
        self.watch: tuple[str, frozenset[int]] | None = None
        self.touch_steps = 0
        self.touch_peak_n = 0.0  # the largest normal force [N] of such a contact since it was set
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
        touched = False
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
            if self.watch is not None and side == self.watch[0] and other in self.watch[1]:
                mj.mj_contactForce(m, d, k, self._force)  # a touch: a contact with a normal force
                touched = touched or bool(self._force[0] > 1e-6)
                self.touch_peak_n = max(self.touch_peak_n, float(self._force[0]))
            if side is None or other not in self.rigid_part:
                continue
            part = self.rigid_part[other]
            if (side, part) in self.exempt:
                continue
            mj.mj_contactForce(m, d, k, self._force)
            if abs(self._force[0]) > self.cfg.rigid_force_limit_n:
                self._event("rigid_contact", side, part, float(abs(self._force[0])), arm_g,
                            float(-c.dist))
        self.touch_steps += touched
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
