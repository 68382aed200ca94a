"""Screening one push: the direction (Eq. 27 or the clearing push), then the pre-contact
pose by an OMPL path and the straight TCP segment to the displaced point (Eq. 28).

``Context.push_direction`` picks the geometry (motion/clearing.py): ``paper`` is the
literal Eq. (27) push, one candidate; ``clearing`` (the default) screens the clearing
directions in decreasing predicted clearance, each started δ_pre behind the occluder
centre, then (``sweep_from_view_ray``) the same directions swept from the target's view
ray, and keeps the first feasible one. Before all of them come the candidates whose hold
pose keeps the holding wrist out of the other arm's approach corridor (``hold_clear``,
motion/clearing.py: the same edge and blade starts, carried further where needed,
``*_long``), so the approaching arm does not meet the arm that holds the leaf. When every
candidate fails, the violation of the first (best-predicted) candidate is reported, and
the message says how many directions were tried.
"""

from __future__ import annotations

import time
from dataclasses import replace
from functools import partial

import numpy as np

from agrilogic.violation import Violation
from motion.camera import FloatArray, frozen_array
from motion.clearing import (
    GRIPPER_CLEARANCE_M,
    HOLD_MARGIN_M,
    PushCandidate,
    axis_distance_m,
    box_in_view_plane,
    calibrated_clearance,
    clearance_tier,
    clearing_candidates,
    hold_clear,
    paper_candidate,
)
from motion.errors import IKFailure, PlanningFailure
from motion.ik import IKConfig
from motion.planning import CartesianPath, cartesian_segment
from motion.primitives import Goal, Pose, straight_segment
from motion.robot import RobotModel
from motion.scene3d import ObjectGeometry
from motion.screening import (
    ActionResult,
    Context,
    GoalResult,
    contact_violation,
    full_q,
    locate,
    move,
    object_label,
    reach,
    violation,
    who,
)
from motion.tilt import tilted_orientations
from motion.wrist import DEFAULT_TOOL_RADIUS_M, tool_radius_m, wrist_radius_m

# The largest tool [m] that may start a push inside the leaf's box (``*_blade``, ``*_sweep``);
# its blade starts are screened before the tilted edge starts. On ripe_leaf_occluded seeds
# 0-39 the embedded 0.04-m gripper cleared the view in 24 of 39 accepted pushes with that
# order and 21 of 39 with edge starts first. A larger tool (the RB-Y1's 0.075-m wrist) drags
# the leaf on its way to a start inside the blade: in the 100-trial RB-Y1 campaign of
# 2026-12-17 such pushes cleared the view in 1 of 9 trials, the edge starts in 13 of 19
# (BENCHMARKS.md, issue #14), so a larger tool screens edge starts only.
BLADE_TOOL_RADIUS_MAX_M = 0.05


def direction_family(name: str) -> str:
    """A candidate's direction without its start and length variants (``side_away_blade_long``
    -> ``side_away``): a closed-loop revision tries another family first."""
    for suffix in ("_long", "_sweep", "_blade"):
        name = name.replace(suffix, "")
    return name


def hold_clearance_m(robot: RobotModel, side: str) -> float:
    """The least distance [m] of ``side``'s holding TCP from the other arm's approach axis:
    the two wrist radii plus :data:`~motion.clearing.HOLD_MARGIN_M` (0.17 m for the RB-Y1,
    0.11 m for the embedded arm)."""
    other = "left" if side == "right" else "right"
    return wrist_radius_m(robot, side) + wrist_radius_m(robot, other) + HOLD_MARGIN_M


def edge_clearance_m(robot: RobotModel, side: str) -> float:
    """How far [m] beyond the leaf box's edge ``side``'s edge start begins: its tool radius
    (motion/wrist.py) plus 5 mm (0.045 m for the embedded arm, as GRIPPER_CLEARANCE_M;
    0.08 m for the RB-Y1, whose 0.075-m wrist capsule reaches past the TCP)."""
    return tool_radius_m(robot, side) + (GRIPPER_CLEARANCE_M - DEFAULT_TOOL_RADIUS_M)


def push_candidates(ctx: Context, occ: ObjectGeometry, tar: ObjectGeometry, alpha_m: float,
                    precontact_m: float, hold_clearance: float | None = None,
                    edge_clearance: float = GRIPPER_CLEARANCE_M) -> tuple[PushCandidate, ...]:
    """The directions to screen, in order (one for ``paper``).

    ``hold_clearance`` [m] (clearing only): screen first the edge and blade starts whose
    hold pose is at least this far from the target's approach axis, carried further where
    needed (``*_long``, :func:`~motion.clearing.hold_clear`), each group in its usual order;
    then the rest as before. None: the order as before. ``edge_clearance`` [m]: how far
    beyond the leaf box's edge the edge starts begin (:func:`edge_clearance_m`).

    Raises:
        ValueError: ``paper`` with coinciding occluder and target centres, or no clearing
            direction exists (both centres on one view ray and no up direction).
    """
    if ctx.push_direction == "paper":
        return (paper_candidate(occ.p_base, tar.p_base, ctx.R_ee_base, alpha_m, precontact_m),)
    cam = ctx.scene.camera
    z, centre = cam.z_base, np.asarray(cam.T_base_camera)[:3, 3]
    t_box = box_in_view_plane(tar.p_base, tar.half_width_m, tar.half_height_m, z, centre,
                              tar.depth_m)
    o_box = box_in_view_plane(occ.p_base, occ.half_width_m, occ.half_height_m, z, centre,
                              tar.depth_m)
    half = (occ.half_width_m, occ.half_height_m)  # start beside the blade's edge (clearing.py)
    out = clearing_candidates(occ.p_base, tar.p_base, t_box, o_box, z, ctx.R_ee_base, alpha_m,
                              precontact_m, occ_half_m=half, clearance_m=edge_clearance)
    # fall-backs: the same directions started δ_pre behind the occluder centre, inside the
    # blade (the clearing push before issue #14's second half)
    out += tuple(replace(c, name=f"{c.name}_blade") for c in clearing_candidates(
        occ.p_base, tar.p_base, t_box, o_box, z, ctx.R_ee_base, alpha_m, precontact_m))
    if hold_clearance is not None:
        # first the edge starts as they are, then the hold poses out of the approach corridor
        # (carried further where needed), then the rest; the approach may tilt away from a
        # holding arm (screening.py), and a leaf carried 0.08 m stays on the tool more often
        # than one carried 0.20 m (docs/sim.md "The push")
        edge = tuple(c for c in out if "_blade" not in c.name)
        held = [hold_clear(c, tar.p_base, z, hold_clearance, alpha_m, t_box, o_box) for c in out]
        held_new = tuple(h for h in held if h is not None and h not in edge)
        out = edge + held_new + tuple(c for c in out if c not in edge and c not in held_new)
        if ctx.avoid_pushed_leaf:  # edge starts: go around the leaf
            out = tuple(replace(c, avoid_leaf=True) if "_blade" not in c.name else c
                        for c in out)
    if ctx.sweep_from_view_ray:  # fall-backs: the same directions, swept from the view ray
        out += tuple(replace(c, name=f"{c.name}_sweep") for c in clearing_candidates(
            occ.p_base, tar.p_base, t_box, o_box, z, ctx.R_ee_base, alpha_m, precontact_m,
            centre))
    if not out:
        raise ValueError("no direction perpendicular to the approach axis")
    if ctx.push_direction == "ranked":  # by tier, then calibrated clearance (ties: the order above)
        order = sorted(range(len(out)), key=lambda k: (
            clearance_tier(out[k].name, out[k].predicted_clearance),
            -round(calibrated_clearance(out[k].name, out[k].predicted_clearance), 6), k))
        out = tuple(out[k] for k in order)
    return out


def _try(ctx: Context, step: int, arm: str, side: str, object_id: int, cand: PushCandidate,
         alpha_m: float, segment_step_m: float, p_tar: FloatArray | None = None
         ) -> ActionResult:
    head = who(step, "push", arm, side)
    base = partial(ActionResult, step, "push", arm, side, object_id, push_candidate=cand.name,
                   orientation=cand.orientation,
                   predicted_clearance=(None if np.isnan(cand.predicted_clearance)
                                        else round(cand.predicted_clearance, 4)),
                   push_length_m=round(float(np.linalg.norm(cand.end.pose.p
                                                            - cand.precontact.pose.p)), 4),
                   hold_axis_m=(round(axis_distance_m(cand.end.pose.p, p_tar, ctx.scene.camera
                                                      .z_base), 4)
                                if p_tar is not None else None))
    label = object_label(ctx, object_id)
    pre, end = cand.precontact, cand.end
    objects = (object_id,)
    # around the leaf to an edge start (collision.py); the straight push may touch it
    checker = ctx.world.checker(blocking=(object_id,) if cand.avoid_leaf else ())
    pushing = ctx.world.checker() if cand.avoid_leaf else checker
    what = f"the pre-contact pose of {label} ({cand.name} push)"
    q_pre = reach(ctx, pre, side, checker, step, head, what, objects, ctx.seed * 1009 + step)
    if isinstance(q_pre, Violation):
        return base(goals=(GoalResult(pre.label, pre, None),), violations=(q_pre,))
    sl = ctx.robot.arm(side).q_slice
    goals = [GoalResult(pre.label, pre, frozen_array(q_pre[sl]))]
    path = move(ctx, q_pre, side, checker, step, head, what, objects)
    if isinstance(path, Violation):
        return base(goals=(*goals, GoalResult(end.label, end, None)), violations=(path,))
    t0 = time.perf_counter()
    poses = straight_segment(pre.pose, end.pose, segment_step_m)
    eq = "Eq. 28" if cand.name == "paper" else f"{cand.name}, Eq. 28 with a clearing direction"
    line = f"the straight push of {label} by {alpha_m:.2f} m ({eq})"
    result: CartesianPath | Violation
    try:
        result = cartesian_segment(ctx.robot, pushing, side, q_pre, poses,
                                   IKConfig(restarts=0), ctx.planning)
    except IKFailure as exc:
        result = violation("ik_unreachable" if exc.reason != "joint_limits" else "joint_limits",
                           f"{head}: the {side} tool cannot follow {line} ({exc})", step, objects,
                           "motion/planning.py:cartesian_segment")
    except PlanningFailure as exc:
        if exc.reason == "collision":
            result = contact_violation(ctx, pushing.contacts(np.asarray(exc.q_blocked)), step,
                                       head, f"during {line}", objects,
                                       "motion/planning.py:cartesian_segment")
        else:
            result = violation("no_path", f"{head}: {line} needs a joint jump larger than "
                               f"{ctx.planning.max_jump_rad:.2f} rad", step, objects,
                               "motion/planning.py:cartesian_segment", exc.reason)
    ctx.timings["segment_ms"] = ctx.timings.get("segment_ms", 0.0) + (time.perf_counter() - t0) * 1e3
    if isinstance(result, Violation):
        return base(goals=(*goals, GoalResult(end.label, end, None)), path=path,
                    violations=(result,))
    goals.append(GoalResult(end.label, end, frozen_array(result.waypoints[-1])))
    return base(goals=tuple(goals), path=path, segment=result)


def with_tilts(ctx: Context, cands: tuple[PushCandidate, ...], tool_radius: float
               ) -> tuple[PushCandidate, ...]:
    """The candidates with their tool orientations, in screening order. A tilted tool keeps
    the segment (⊥ z^B) and turns both poses (motion/tilt.py).

    With a tool of at most :data:`BLADE_TOOL_RADIUS_MAX_M` (``tool_radius`` [m]), every
    candidate with the camera-facing tool comes first, then every candidate with each tilt.
    With a larger tool, the plain edge starts come first with every orientation, then the
    edge starts carried further (``*_long``) likewise, and the sideways pushes
    (``side_away``, then ``side_away_long``) only after every other direction: the RB-Y1's
    wrist carried the leaf clear in 8 of 33 executed ``side_away`` pushes against 30 of 40
    ``away``/``up`` ones (docs/sim.md "The push", issue #14). Its blade starts and sweeps
    are not screened: they put the tool inside the leaf's box, and a large tool drags the
    leaf on its way there (docs/sim.md)."""
    plain = tuple(c for c in cands if not any(t in c.name for t in ("_blade", "_long", "_sweep")))
    rest = tuple(c for c in cands if c not in plain)
    if tool_radius > BLADE_TOOL_RADIUS_MAX_M:
        rest = tuple(c for c in rest if not any(t in c.name for t in ("_blade", "_sweep")))
    out: list[PushCandidate] = []
    groups: tuple[tuple[PushCandidate, ...], ...] = (plain + rest,)
    if tool_radius > BLADE_TOOL_RADIUS_MAX_M:
        def sideways(c: PushCandidate) -> bool:
            return c.name.startswith("side_away")

        groups = (tuple(c for c in plain if not sideways(c)), tuple(c for c in rest if not sideways(c)),
                  tuple(c for c in plain if sideways(c)), tuple(c for c in rest if sideways(c)))
    for group in groups:
        for name, rot in tilted_orientations(ctx.R_ee_base, ctx.tool_tilts_deg):
            out += [c if name == "camera" else replace(
                c, orientation=name,
                precontact=Goal(c.precontact.label, Pose(rot, c.precontact.pose.p)),
                end=Goal(c.end.label, Pose(rot, c.end.pose.p))) for c in group]
    return tuple(out)


def screen_push(ctx: Context, step: int, arm: str, side: str, object_id: int,
                target_id: int | None, alpha_m: float, precontact_m: float,
                segment_step_m: float) -> ActionResult:
    """Push: screen the candidate directions in order; the first feasible one is kept and
    ``ctx.q`` advances to its end configuration. A rigid occluder is never pushed."""
    head = who(step, "push", arm, side)
    base = partial(ActionResult, step, "push", arm, side, object_id)
    occ = locate(ctx, object_id, step, head, "occluder")
    if isinstance(occ, Violation):
        return base(violations=(occ,))
    label = object_label(ctx, object_id)
    if occ.rigid:
        return base(violations=(violation(
            "collision_rigid", f"{head}: {label} is rigid and may not be touched; only flexible "
            f"objects (leaves) can be pushed", step, (object_id,), "motion/push.py:screen_push",
            f"push {label}", obstacle_id=object_id),))
    if target_id is None:
        return base(violations=(violation(
            "push_degenerate", f"{head}: the push direction needs the plan's target, "
            "but target_id is null", step, (object_id,), "motion/push.py:push_candidates"),))
    tar = locate(ctx, target_id, step, head, "target")
    if isinstance(tar, Violation):
        return base(violations=(tar,))
    try:
        cands = push_candidates(ctx, occ, tar, alpha_m, precontact_m,
                                hold_clearance_m(ctx.robot, side),
                                edge_clearance_m(ctx.robot, side))
        cands = with_tilts(ctx, cands, tool_radius_m(ctx.robot, side))
        if ctx.tried_pushes:  # a closed-loop revision: the directions that did not clear go last
            tried = {(o, direction_family(n)) for o, n in ctx.tried_pushes}
            old = [(object_id, direction_family(c.name)) in tried for c in cands]
            cands = (tuple(c for c, o in zip(cands, old, strict=True) if not o)
                     + tuple(c for c, o in zip(cands, old, strict=True) if o))
        directions = sum(c.orientation == "camera" for c in cands)  # those screened, untilted
    except ValueError as exc:
        return base(violations=(violation(
            "push_degenerate", f"{head}: cannot push {label} away from the target: {exc}", step,
            (object_id, target_id), "motion/push.py:push_candidates"),))
    start = ctx.push_start.get(step, 0)  # > 0: the gate backtracks past earlier directions
    if start >= len(cands):
        return base(violations=(violation(
            "push_degenerate", f"{head}: no push direction of {label} is left to try after "
            f"the {len(cands)} screened", step, (object_id, target_id),
            "motion/push.py:screen_push"),), push_candidates_tried=len(cands))
    first: ActionResult | None = None
    for k, cand in enumerate(cands[start:], start=start + 1):
        res = _try(ctx, step, arm, side, object_id, cand, alpha_m, segment_step_m, tar.p_base)
        if res.feasible:
            assert res.segment is not None
            ctx.q = full_q(ctx, side, res.segment.waypoints[-1])
            ctx.pushed.add(object_id)
            return replace(res, push_candidates_tried=k)
        first = first or res
    assert first is not None
    if len(cands) > 1:
        note = (f" (best of {directions} push directions, {len(cands)} candidates with the "
                f"tool orientations; every one is infeasible)")
        first = replace(first, violations=tuple(
            replace(v, message=v.message + note) for v in first.violations))
    return replace(first, push_candidates_tried=len(cands))
