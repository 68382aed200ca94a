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
revision (a revision the verifier rejects still ends the trial). Under ``aim`` ``access`` the loop
also looks after an approach: where the gripper met a leaf on the access rays, it backs out and
approaches again aimed anew (agrilogic/sim/loop_aim.py, agrilogic/sim/aim.py). The settings and records are in
agrilogic/sim/loop_records.py.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np

from agrilogic.errors import AgrilogicError
from agrilogic.plan import Action, Plan
from agrilogic.scene import Scene
from agrilogic.sim.access import AccessCheck, check_access
from agrilogic.sim.bundle import SimScene
from agrilogic.sim.executable import look_scene, visible_fraction
from agrilogic.sim.loop_aim import aims_here, approach_again, free_sides, q_now, set_roles
from agrilogic.sim.loop_records import (
    AT_MAX_PUSHES,
    DEFAULT_AIM,
    DEFAULT_MAX_PUSHES,
    DEFAULT_PUSH_DIRECTION,
    PROTOCOLS,
    Looker,
    LoopConfig,
    LoopResult,
    PushRecord,
    Reviser,
    Revision,
    Seen,
    aim_for,
    push_direction_for,
    revision_json,
)
from agrilogic.sim.outcome import ActionResult, ExecConfig
from agrilogic.sim.plan_screen import PlanScreen, screen_from
from agrilogic.sim.rest import leaf_dofs, wait_for_rest
from agrilogic.sim.rig import T_BASE_CAMERA
from agrilogic.sim.robot_servo import SIDES, RobotServo
from agrilogic.sim.track import along_line, stop_at_waypoints
from agrilogic.sim.withdraw import TracedPath, withdraw
from motion.report import FeasibilityReport
from motion.screening import ActionResult as MotionActionResult

if TYPE_CHECKING:
    import mujoco  # the sim extra: imported where the simulation runs

__all__ = ["AT_MAX_PUSHES", "DEFAULT_AIM", "DEFAULT_MAX_PUSHES", "DEFAULT_PUSH_DIRECTION", "PROTOCOLS", "Looker",
           "LoopConfig", "LoopResult", "PushRecord", "Revision", "Reviser", "Seen", "aim_for", "part_geoms",
           "push_direction_for", "revision_json", "run_actions"]

# the head camera's optical axis in the base frame B (the push record's depth offsets)
_VIEW_AXIS_B = np.asarray(T_BASE_CAMERA[:3, 2], dtype=np.float64) / float(np.linalg.norm(T_BASE_CAMERA[:3, 2]))


def part_geoms(sim: SimScene, part: int) -> frozenset[int]:
    """The MuJoCo geoms of canopy part ``part``."""
    return frozenset(g for g, p in enumerate(sim.compiled.geom_part[:-1]) if int(p) == part)


def object_part(scene: Scene, object_id: int) -> int | None:
    """The canopy part behind the planned-on object ``object_id`` of ``scene``: None for a false
    detection (its ``sim_part`` is None, agrilogic/sim/perceived.py) or an id the scene lacks."""
    for o in scene.objects:
        if o.id == object_id:
            part = o.extras.get("sim_part")
            return None if part is None else int(part)
    return None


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
        side = res.side
        oid = res.object_id
        assert res.path is not None and oid is not None  # a feasible action always has its path and object
        push = res.primitive == "push"
        if push:
            pushed = object_part(scene, oid)  # None: a false detection, whose push meets no leaf
            geoms = frozenset() if pushed is None else part_geoms(sim, pushed)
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
            if aims_here(loop, out, res, target, fruit):
                res, goal, err, rot = approach_again(sim, ex, gate, plan, out, res, look_scene_now, part,
                                                      free_sides(out, primary), config)
                side, primary = res.side, set_roles(ex, res.side, part)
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
                           q_now(gate, ex), primary, tried)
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
