"""Executing a screened plan with a look after every push (docs/sim.md "The closed loop").

Both protocols run the gate's actions in order (:func:`run_actions`) and measure every push:
whether the pushing arm touched the occluder (MuJoCo contacts between that arm's geoms and the
occluder's geoms, on the path to the pre-contact pose and on the straight segment), how far
the occluder moved (its geoms' mean centre, at rest after the push against just before it),
and the target's visible fraction and access rays (:mod:`agrilogic.sim.access`) from the
approach pose of the screened plan, before and after. After each push the scene is rendered
again from the same camera (the look, RGB-D and ground truth) while the pushing arm holds.
Under a perception model the look is the robot's own (``LoopConfig.look``,
agrilogic/eval/trial/look.py): the model on the new frame decides whether the view is clear
and what a revision pushes; the simulator's measurement is recorded beside it.

``single`` (the paper's protocol, the default): the measurements change nothing, the plan runs
open loop. ``closed``: when the look finds a leaf on an access ray, the trial's
:class:`Reviser` proposes a revision, the whole sequence so far plus one more push and the
approach, verified by clingo with the rules in ``asp/``; an accepted revision's remaining
actions are screened by the motion gate from the arms' present joint positions on the new
look's geometry, and only then does an arm move; under ``ranked`` that screening may give the
push to the other arm (``MotionGateConfig.clearing_pusher``), and the arms swap roles. A rejected or
infeasible revision ends the trial before the approach; so do ``max_pushes`` pushes without a
clear view, unless ``at_max_pushes`` is ``approach`` or ``withdraw`` (agrilogic/sim/withdraw.py):
then the screened approach runs anyway, at ``max_pushes`` and when the gate finds no feasible
revision (a revision the verifier rejects still ends the trial).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import partial
from typing import TYPE_CHECKING, Protocol

import numpy as np

from agrilogic.errors import AgrilogicError, InputError
from agrilogic.plan import Action, Plan, PlanJson
from agrilogic.scene import Scene
from agrilogic.sim.access import AccessCheck, check_access
from agrilogic.sim.aim import Aim, aim_approach, approach_only
from agrilogic.sim.bundle import SimScene
from agrilogic.sim.executable import look_scene, visible_fraction
from agrilogic.sim.ground_truth import GroundTruthGraph
from agrilogic.sim.outcome import ActionResult, ExecConfig
from agrilogic.sim.plan_screen import PlanScreen, screen_from
from agrilogic.sim.render import Observation
from agrilogic.sim.rest import leaf_dofs, wait_for_rest
from agrilogic.sim.rig import T_BASE_CAMERA
from agrilogic.sim.robot_servo import SIDES, RobotServo
from agrilogic.sim.track import along_line, stop_at_waypoints
from agrilogic.sim.withdraw import TracedPath, withdraw
from motion.camera import FloatArray
from motion.primitives import Pose
from motion.report import FeasibilityReport
from motion.screening import ActionResult as MotionActionResult

if TYPE_CHECKING:
    import mujoco  # the sim extra: imported where the simulation runs

PROTOCOLS = ("single", "closed")
# What the closed loop does when it can push no more without a clear view (--max-pushes pushes, or,
# unless ``stop``, no revision the motion gate can screen): stop before the approach (the default:
# approach only when clear), or approach anyway (the gate screened that approach from the arms' joints
# before the last push; the record says ``approached_uncleared``). ``withdraw``: as ``approach``, but
# first the pushing arm retraces its executed joint paths (every segment and leg of its pushes, in
# reverse) back to where it started, so the approaching gripper meets a free leaf rather than one
# pinned by the holding tool (``withdrawn``).
AT_MAX_PUSHES = ("stop", "approach", "withdraw")

# The push geometry a protocol uses when --push-direction is not given: the closed loop ranks the
# candidates by calibrated clearance (issue #26 measured it above ``clearing`` on every seed), the
# single-shot protocol keeps ``clearing`` so the paper-comparison rows stay as they were.
DEFAULT_PUSH_DIRECTION = {"single": "clearing", "closed": "ranked"}
# Three pushes in all (the planned one and two revisions): the gate's best direction, then a
# re-push or a second occluder from the new look; each push and look costs about 2-4 s of
# simulated time, against the paper's 9.8 s cooperative mean.
DEFAULT_MAX_PUSHES = 3
# Under ``aim`` access: the most approaches of the target in a trial, the first included (each
# after a look; agrilogic/sim/aim.py).
APPROACH_ATTEMPTS = 3
# the head camera's optical axis in the base frame B (the push record's depth offsets)
_VIEW_AXIS_B = np.asarray(T_BASE_CAMERA[:3, 2], dtype=np.float64) / float(np.linalg.norm(T_BASE_CAMERA[:3, 2]))


# Whether the closed loop aims an approach whose access rays are blocked (agrilogic/sim/aim.py) when
# --aim is not given: it does (issue #26: 5 of 6 cooperative failures on embedded seeds 0 and 1 it
# re-ran reached a clear access); the single-shot protocol runs the plan as screened.
DEFAULT_AIM = {"single": "none", "closed": "access"}


def aim_for(loop: str, given: str | None) -> str:
    """``--aim`` as given, else the protocol's default (:data:`DEFAULT_AIM`).

    Raises:
        InputError: ``access`` under the single-shot protocol (it looks only in the closed loop).
    """
    if given == "access" and loop != "closed":
        raise InputError("--aim access", "the approach is aimed by the closed loop's look: add --loop closed")
    return given if given is not None else DEFAULT_AIM.get(loop, "none")


def push_direction_for(loop: str, given: str | None) -> str:
    """``--push-direction`` as given, else the protocol's default (:data:`DEFAULT_PUSH_DIRECTION`)."""
    return given if given is not None else DEFAULT_PUSH_DIRECTION.get(loop, "clearing")


@dataclass(frozen=True)
class Revision:
    """A proposed revision: the cumulative plan, clingo's verdict and its error codes."""

    plan: Plan | None
    verified: bool
    violations: tuple[str, ...] = ()
    reason: str | None = None


class Reviser(Protocol):
    """Proposes and verifies a revision from the actions executed so far, the objects whose
    leaves block access rays (most rays first) and the new look's scene."""

    def __call__(self, executed: Sequence[Action], blocking: Sequence[int], scene: Scene) -> Revision: ...


@dataclass(frozen=True)
class Seen:
    """The robot's own look after a push (a :class:`Looker`'s answer): whether the view of the
    target is clear, the objects in its way (the plan's ids, the most in the way first), the scene
    a revision is screened on (the plan's ids; None: the look's ground truth) and what was
    seen (the push record's ``seen``)."""

    clear: bool
    blocking: tuple[int, ...] = ()
    graph: Scene | None = None
    record: Mapping[str, object] = field(default_factory=dict)


class Looker(Protocol):
    """The robot's look at the frame rendered after push ``push`` (0-based), given that frame
    (``obs``) and its ground truth (``graph``): agrilogic/eval/trial/look.py under a perception model."""

    def __call__(self, obs: Observation, graph: GroundTruthGraph, push: int) -> Seen: ...


@dataclass(frozen=True)
class LoopConfig:
    """The protocol (``single`` | ``closed``), the most pushes in all, the reviser, and what
    happens at ``max_pushes`` without a clear view (:data:`AT_MAX_PUSHES`)."""

    protocol: str = "single"
    max_pushes: int = DEFAULT_MAX_PUSHES
    reviser: Reviser | None = field(default=None, compare=False, repr=False)
    at_max_pushes: str = "stop"
    # the robot's own look (a perception model); None: the simulator's access rays decide
    look: Looker | None = field(default=None, compare=False, repr=False)
    # closed loop, before an approach whose access rays are blocked: ``none`` or ``access``
    # (re-aim the approach at the orientation that sees the target best, agrilogic/sim/aim.py)
    aim: str = "none"


@dataclass(frozen=True)
class PushRecord:
    """What one executed push did (lengths in metres)."""

    index: int
    object_id: int
    side: str
    direction: str | None
    orientation: str | None
    predicted_clearance: float | None
    contact_steps: int  # sim steps with the arm touching the occluder on the straight segment
    contact_path_steps: int  # ... on the path to the pre-contact pose
    contact_peak_n: float  # the largest normal force of those contacts, path and segment [N]
    occluder_displacement_m: float | None
    visible_fraction_before: float | None
    visible_fraction_after: float | None
    access_before: AccessCheck | None
    access_after: AccessCheck | None
    revision: int
    seen: Seen | None = None  # the robot's own look (LoopConfig.look), beside the simulator's measurement
    # how far the straight segment's start (the TCP) lies in front of the occluder's geoms' centre
    # along the camera's optical axis, before the push [m]; > 0: between the camera and the leaf
    tool_front_of_occluder_m: float | None = None

    @property
    def clear_after(self) -> bool:
        """The simulator's verdict: no leaf on an access ray (True where none was cast)."""
        return self.access_after is None or self.access_after.clear

    @property
    def verdict_clear(self) -> bool:
        """What the loop acts on: the robot's own look where it has one, else the simulator's."""
        return self.seen.clear if self.seen is not None else self.clear_after

    def to_json(self) -> dict[str, object]:
        def blocked(a: AccessCheck | None) -> int | None:
            return None if a is None else a.leaf_blocked

        def r(x: float | None) -> float | None:
            return None if x is None else round(float(x), 4)

        out: dict[str, object] = {
                "index": self.index, "object_id": self.object_id, "arm": "secondary", "side": self.side,
                "direction": self.direction, "orientation": self.orientation,
                "predicted_clearance": self.predicted_clearance,
                "contact_occluder": self.contact_steps > 0, "contact_occluder_steps": self.contact_steps,
                "contact_occluder_path": self.contact_path_steps > 0,
                "contact_occluder_peak_n": round(self.contact_peak_n, 4),
                "occluder_displacement_m": r(self.occluder_displacement_m),
                "tool_front_of_occluder_m": r(self.tool_front_of_occluder_m),
                "visible_fraction_before": r(self.visible_fraction_before),
                "visible_fraction_after": r(self.visible_fraction_after),
                "access_rays_total": 0 if self.access_after is None else self.access_after.rays,
                "access_rays_blocked_before": blocked(self.access_before),
                "access_rays_blocked_after": blocked(self.access_after),
                "access_rays_clear_before": None if self.access_before is None else self.access_before.clear,
                "access_rays_clear_after": None if self.access_after is None else self.access_after.clear,
                "clear_after": self.clear_after, "revision": self.revision}
        if self.seen is not None:  # records of looks by the simulator alone keep their fields
            out["seen"] = dict(self.seen.record)
        return out


@dataclass
class LoopResult:
    """The executed actions, the push records, the approach's access check and the loop's log."""

    results: list[ActionResult] = field(default_factory=list)
    pushes: list[PushRecord] = field(default_factory=list)
    access: AccessCheck | None = None
    revisions: list[dict[str, object]] = field(default_factory=list)
    executed: list[Action] = field(default_factory=list)
    observations: int = 0
    extra_time_s: float = 0.0
    end: str = "no_push"
    reasons: list[str] = field(default_factory=list)
    approached_uncleared: bool = False
    withdrawn: tuple[str, ...] = ()  # under ``withdraw``: the arms that retraced their pushes
    aims: list[Aim] = field(default_factory=list)  # under ``aim`` access: each look before an approach

    def loop_json(self, loop: LoopConfig) -> dict[str, object]:
        out: dict[str, object] = {"protocol": loop.protocol, "max_pushes": loop.max_pushes,
               "observations": self.observations, "revisions": list(self.revisions),
               "extra_time_s": round(self.extra_time_s, 3), "end": self.end}
        if loop.at_max_pushes != "stop":  # records from before the option keep their fields
            out.update(at_max_pushes=loop.at_max_pushes, approached_uncleared=self.approached_uncleared)
        if loop.at_max_pushes == "withdraw":
            out["withdrawn"] = list(self.withdrawn)
        if loop.aim != "none":
            out.update(aim=loop.aim, aims=[a.to_json() for a in self.aims])
        if loop.look is not None:  # the robot's own look decided; how often the simulator's agreed
            seen = [p for p in self.pushes if p.seen is not None]
            out.update(look="robot", looks_agreeing_with_simulator=sum(p.seen.clear == p.clear_after
                                                                       for p in seen if p.seen is not None))
        return out


def part_geoms(sim: SimScene, part: int) -> frozenset[int]:
    """The MuJoCo geoms of canopy part ``part``."""
    return frozenset(g for g, p in enumerate(sim.compiled.geom_part[:-1]) if int(p) == part)


def _centre(data: mujoco.MjData, geoms: frozenset[int]) -> np.ndarray | None:
    if not geoms:
        return None
    centre: np.ndarray = np.mean([np.asarray(data.geom_xpos[g]) for g in sorted(geoms)], axis=0)
    return centre


def _approach_p(actions: Sequence[MotionActionResult], target: int | None) -> np.ndarray | None:
    for res in actions:
        if res.primitive == "approach" and res.object_id == target and res.goals:
            return np.asarray(res.goals[-1].goal.pose.p, dtype=np.float64)
    return None


def _blocking_objects(acc: AccessCheck | None, scene: Scene) -> list[int]:
    if acc is None:
        return []
    by_part = {int(o.extras["sim_part"]): o.id for o in scene.objects if o.extras.get("sim_part")}
    return [by_part[p] for p, _ in acc.leaf_hits if p in by_part]


def _q_now(gate: PlanScreen, ex: RobotServo) -> FloatArray:
    robot = gate.robot
    q = np.array(robot.q_home, dtype=np.float64)
    for s in SIDES:
        q[robot.arm(s).q_slice] = ex.q(s)
    return q


def run_actions(sim: SimScene, ex: RobotServo, gate: PlanScreen, report: FeasibilityReport, plan: Plan,
                config: ExecConfig, loop: LoopConfig, target_part: int | None, scene: Scene) -> LoopResult:
    """Execute ``report``'s actions (the gate's screening of ``plan`` on ``scene``, the scene the
    plan's ids refer to) with a look after every push; under ``closed`` revise until the view is
    clear (module docstring)."""
    out = LoopResult()
    target = plan.target_id
    actions, planned = list(report.actions), list(plan.actions)
    approach_p = _approach_p(actions, target)
    part = -1 if target_part is None else int(target_part)
    fruit = target_part is not None and sim.canopy.part(part).kind == "fruit"
    vf = visible_fraction(scene, target_part)
    v, acc_max = config.joint_speed_rad_s, config.joint_accel_rad_s2
    revision, k = 0, 0
    primary = report.primary_side  # a revision may give the push to the other arm (clearing_pusher)
    t_revision: float | None = None
    trail: dict[str, list[TracedPath]] = {s: [] for s in SIDES}  # each arm's executed push paths
    look_scene_now = scene  # the scene of the latest look (a revision or an aim is screened on it)
    while k < len(actions):
        res = actions[k]
        if _aims_here(loop, out, res, target, fruit):
            aimed = _aim(sim, ex, gate, plan, out, res, look_scene_now, part, _free_sides(out, primary))
            if aimed is not None:
                actions[k] = res = aimed
                approach_p = _approach_p([res], target)
                primary = _roles(ex, res.side, part)
        side = res.side
        oid = res.object_id
        assert res.path is not None and oid is not None  # a feasible action always has its path and object
        push = res.primitive == "push"
        if push:
            geoms = part_geoms(sim, next((int(o.extras["sim_part"]) for o in scene.objects
                                          if o.id == oid), 0))
            before = check_access(sim, approach_p, part) \
                if fruit and approach_p is not None else None
            centre0 = _centre(ex.data, geoms)
            tool_front = None if centre0 is None or not res.goals else \
                float((centre0 - np.asarray(res.goals[0].goal.pose.p)) @ _VIEW_AXIS_B)
            ex.watch, ex.touch_steps, ex.touch_peak_n = (side, geoms), 0, 0.0
        lag, dev = ex.follow(side, stop_at_waypoints(np.asarray(res.path.waypoints), v, acc_max))
        if push:
            trail[side].append(TracedPath(np.asarray(res.path.waypoints, dtype=np.float64)))
        goal = res.goals[-1].goal.pose
        path_touch = ex.touch_steps
        if push:
            assert res.segment is not None
            seg = res.segment
            ex.touch_steps = 0
            lag2, dev = ex.follow(side, along_line(np.asarray(seg.waypoints), seg.length_m,
                                                   config.contact_speed_m_s, v, acc_max),
                                  line=(np.asarray(res.goals[0].goal.pose.p), np.asarray(goal.p)))
            lag = max(lag, lag2)
            trail[side].append(TracedPath(np.asarray(seg.waypoints, dtype=np.float64), seg.length_m))
        seg_touch = ex.touch_steps
        ex.watch = None
        ex.wait(config.settle_s)
        err, rot = ex.goal_error(side, goal.p, goal.R)
        if res.primitive == "approach" and target_part is not None and \
                res.object_id == target and out.access is None:
            out.access = check_access(sim, ex.tcp(side)[0], int(target_part))
            if _aims_here(loop, out, res, target, fruit, after=True):
                res, goal, err, rot = _approach_again(sim, ex, gate, plan, out, res, look_scene_now, part,
                                                      _free_sides(out, primary), config)
                side, primary = res.side, _roles(ex, res.side, part)
        look = None
        if push:
            wait_for_rest(ex._step, ex.data, leaf_dofs(ex.model), config)
            obs, graph = sim.reobserve(scene.scene_id)
            seen = look_scene_now = look_scene(graph)
            out.observations += 1
            after = check_access(sim, approach_p, part) if fruit and approach_p is not None else None
            vf_after = visible_fraction(seen, target_part)
            c1 = _centre(ex.data, geoms)
            moved = None if centre0 is None or c1 is None else float(np.linalg.norm(c1 - centre0))
            look = PushRecord(k, oid, side, res.push_candidate, res.orientation,
                              getattr(res, "predicted_clearance", None), seg_touch, path_touch,
                              ex.touch_peak_n, moved,
                              vf, vf_after, before, after, revision, tool_front_of_occluder_m=tool_front)
            if loop.look is not None:  # the robot's own look decides (agrilogic/eval/trial/look.py)
                look = dataclasses.replace(look, seen=loop.look(obs, graph, len(out.pushes)))
            out.pushes.append(look)
            vf = vf_after
            if t_revision is not None:
                out.extra_time_s += float(ex.data.time) - t_revision
        p_goal = (float(goal.p[0]), float(goal.p[1]), float(goal.p[2]))
        out.results.append(ActionResult(
            k, res.primitive, res.arm, oid, p_goal, err <= config.reach_tolerance_m, err,
            float(ex.data.time), rot, lag, dev, side, res.orientation, res.push_candidate))
        out.executed.append(planned[k])
        k += 1
        if look is None or loop.protocol != "closed" or look.verdict_clear:
            out.end = "clear" if look is not None else out.end
            continue
        # closed loop: the view is not clear -> revise, verify, screen, or stop here
        if len(out.pushes) >= loop.max_pushes:
            out.end = "max_pushes"
            if _approach_uncleared(ex, loop, out, trail, actions[k:], config):
                continue
            out.reasons.append(f"the view of the target was still blocked after {len(out.pushes)} pushes "
                               f"(--max-pushes {loop.max_pushes}); the primary arm did not approach")
            break
        step = _revise(ex, gate, primary, loop, out, seen, look)
        if step is None:
            # the gate finds no further push: as at --max-pushes (the revision's entry keeps the reason)
            if out.end == "revision_infeasible" and _approach_uncleared(ex, loop, out, trail, actions[k:], config):
                out.reasons.pop()  # the trial goes on
                continue
            break
        rep2, remainder = step
        if rep2.primary_side != primary:  # the other arm pushes now, this one approaches
            primary = rep2.primary_side
            other = "left" if primary == "right" else "right"
            ex.arm_name = {primary: "primary", other: "secondary"}
            ex.exempt = {(r.side, part) for r in rep2.actions
                         if r.primitive == "approach" and r.object_id == target}
        actions, planned = actions[:k] + list(rep2.actions), planned[:k] + remainder
        approach_p = _approach_p(rep2.actions, target)
        revision += 1
        t_revision = float(ex.data.time)
    return out


def _aims_here(loop: LoopConfig, out: LoopResult, res: MotionActionResult, target: int | None,
               fruit: bool, after: bool = False) -> bool:
    """Whether the loop looks before this approach (``aim`` access, the simulator's look): the
    primary arm is about to approach its fruit without a look that found the view clear; with
    ``after``: it has approached, and its access is blocked."""
    if not (loop.protocol == "closed" and loop.aim == "access" and loop.look is None and fruit
            and res.primitive == "approach" and res.object_id == target):
        return False
    if after:
        return out.access is not None and not out.access.clear
    return not out.aims and (out.approached_uncleared or not out.pushes)


def _approach_again(sim: SimScene, ex: RobotServo, gate: PlanScreen, plan: Plan, out: LoopResult,
                    res: MotionActionResult, seen: Scene, part: int, sides: tuple[str, ...], config: ExecConfig
                    ) -> tuple[MotionActionResult, Pose, float, float]:
    """The look after an approach whose access is blocked: the scene is rendered again and the
    approach re-screened, from the joints it started at, with an orientation not yet tried that sees
    the target through fewer blocked rays than this one met; where one is feasible the arm backs out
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
        q0 = _q_now(gate, ex)
        q0[gate.robot.arm(side).q_slice] = np.asarray(res.path.waypoints[0])
        report, aim = aim_approach(gate, approach_only(plan), seen, q0, sides, res.orientation,
                                   out.access.leaf_blocked + out.access.rigid_blocked, partial(_rays, sim, part),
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
            _roles(ex, again.side, part)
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


def _free_sides(out: LoopResult, primary: str) -> tuple[str, ...]:
    """The arms an aimed approach may use: the primary, then the other where it holds no leaf (it
    pushed nothing, or withdrew)."""
    other = "left" if primary == "right" else "right"
    holding = {p.side for p in out.pushes} - set(out.withdrawn)
    return (primary,) if other in holding else (primary, other)


def _roles(ex: RobotServo, primary: str, part: int) -> str:
    """``primary`` approaches the target part now (the executor's arm names and contact exemption)."""
    other = "left" if primary == "right" else "right"
    ex.arm_name = {primary: "primary", other: "secondary"}
    ex.exempt = {(primary, part)}
    return primary


def _aim(sim: SimScene, ex: RobotServo, gate: PlanScreen, plan: Plan, out: LoopResult, res: MotionActionResult,
         seen: Scene, part: int, sides: tuple[str, ...]) -> MotionActionResult | None:
    """The look before an approach (agrilogic/sim/aim.py): after pushes, a new render; the approach
    re-screened where another orientation sees the target through fewer blocked rays."""
    if out.pushes:  # the pushing arm may have withdrawn since the last look: look again
        seen = look_scene(sim.reobserve(seen.scene_id)[1])
        out.observations += 1
    now = check_access(sim, np.asarray(res.goals[-1].goal.pose.p), part) if res.goals else None
    if now is None or now.clear and not now.rigid_blocked:
        return None
    at = out.end if out.pushes else "no_push"
    report, aim = aim_approach(gate, approach_only(plan), seen, _q_now(gate, ex), sides, res.orientation,
                               now.leaf_blocked + now.rigid_blocked, partial(_rays, sim, part), at)
    out.aims.append(aim)
    if report is None:
        return None
    return next(r for r in report.actions if r.primitive == "approach")


def _rays(sim: SimScene, part: int, p: np.ndarray) -> int:
    """Access rays from ``p`` to the target part that meet a leaf or a rigid organ first."""
    acc = check_access(sim, p, part)
    return 0 if acc is None else acc.leaf_blocked + acc.rigid_blocked


def _approach_uncleared(ex: RobotServo, loop: LoopConfig, out: LoopResult, trail: Mapping[str, list[TracedPath]],
                        rest: Sequence[MotionActionResult], config: ExecConfig) -> bool:
    """No push is left and the view is not clear: whether the screened approach in ``rest`` runs anyway
    (``at_max_pushes`` ``approach`` or ``withdraw``). Under ``withdraw`` the arms that pushed and do not
    approach next first go back along their own paths (agrilogic/sim/withdraw.py); the time counts as extra."""
    if loop.at_max_pushes == "stop" or any(a.primitive == "push" for a in rest):
        return False
    out.approached_uncleared = True
    if loop.at_max_pushes != "withdraw":
        return True
    t0 = float(ex.data.time)
    out.withdrawn = withdraw(ex, trail, {a.side for a in rest if a.primitive == "approach"}, SIDES,
                             config.contact_speed_m_s, config.joint_speed_rad_s, config.joint_accel_rad_s2,
                             config.settle_s)
    out.extra_time_s += float(ex.data.time) - t0
    return True


def _revise(ex: RobotServo, gate: PlanScreen, primary: str, loop: LoopConfig, out: LoopResult,
            seen: Scene, look: PushRecord) -> tuple[FeasibilityReport, list[Action]] | None:
    """One revision: proposed and verified by the reviser, then screened from the present
    joint positions; None (with the trial's reason) when it is rejected or infeasible."""
    entry: dict[str, object] = {"after_push": look.index, "plan": None, "verdict": "rejected", "verified": False,
                             "violations": [], "screened": None, "reason": None}
    out.revisions.append(entry)
    if loop.reviser is None:
        reason = "no reviser: the closed loop needs the trial's verifier"
        entry["reason"] = reason
        out.end = "revision_rejected"
        out.reasons.append(reason)
        return None
    if look.seen is not None:  # the robot's look: what it saw in the way, on its own scene graph
        blocking, seen = list(look.seen.blocking), look.seen.graph or seen
    else:
        blocking = _blocking_objects(look.access_after, seen)
    rev = loop.reviser(tuple(out.executed), blocking, seen)
    entry.update(plan=None if rev.plan is None else revision_json(rev.plan), verified=rev.verified,
                 violations=list(rev.violations), reason=rev.reason)
    if not rev.verified or rev.plan is None:
        out.end = "revision_rejected"
        out.reasons.append(f"revision {len(out.revisions)} rejected by the verifier: {rev.reason}")
        return None
    remainder = list(rev.plan.actions[len(out.executed):])
    t0 = time.perf_counter()
    try:
        tried = [(p.object_id, p.direction) for p in out.pushes if p.direction]
        rep2 = screen_from(gate, dataclasses.replace(rev.plan, actions=tuple(remainder)), seen,
                           _q_now(gate, ex), primary, tried)
        errors = [f"{v.code}: {v.message}" for v in rep2.violations if v.is_error]
    except AgrilogicError as exc:
        errors = [exc.one_line()]
    entry["screening_ms"] = round((time.perf_counter() - t0) * 1e3, 1)
    entry["screened"] = not errors
    if errors:
        entry.update(verdict="infeasible", reason="; ".join(errors))
        out.end = "revision_infeasible"
        out.reasons.append(f"revision {len(out.revisions)} is infeasible for the motion gate: {errors[0]}")
        return None
    entry["verdict"] = "accepted"
    assert rep2 is not None  # screened without errors
    entry["pusher_side"] = next((r.side for r in rep2.actions if r.primitive == "push"), None)
    entry["pusher_switched"] = rep2.primary_side != primary
    return rep2, remainder


def revision_json(plan: Plan) -> PlanJson:
    """A revision as its record has it: the plan's JSON without ``evidence`` (a revision states none)."""
    out = plan.to_json()
    del out["evidence"]
    return out
