"""The clearing push: move a flexible occluder out of the line of sight (an alternative to Eq. 27).

Eq. (27) pushes the occluder along v_dir = (p_occ - p_tar)/||.||: from the target towards
the occluder, i.e. mostly towards the camera for a leaf hanging in front of a fruit, which
barely moves the leaf out of the view ray (docs/sim.md measures it). The clearing push moves
the occluder in the plane perpendicular to the approach axis z^B (Eq. 26), away from the
target's centre:

* candidate directions, all unit vectors ⊥ z^B: ``away`` (the part of p_occ - p_tar
  perpendicular to z^B), ``up`` (the base's +z projected), ``up_away`` (their bisector) and
  ``side_away`` (the sideways part of ``away``; left or right);
* each candidate is scored by a cheap geometric estimate, :func:`predicted_clearance`: the
  fraction of the target's box (at its depth, in the plane ⊥ z^B) that the occluder's box,
  scaled onto the target's depth plane by the camera's perspective, stops covering when it
  is moved by α along the direction;
* the pre-contact point is p_occ - s d - δ_front z^B: on the target's side of the
  occluder across the view, and on the occluder's camera side along the view, i.e. on the
  occluder's far side from the target in depth, so the pushing gripper stays clear of the
  target; the end point is p_occ + α d - δ_front z^B (the same depth), Eq. (28) with d.
  The start distance s = max(δ_pre, e_d + GRIPPER_CLEARANCE_M), with e_d the occluder box's
  half extent along d (at its own depth): the gripper starts beside the leaf's edge, not
  inside the blade, so the straight segment meets the leaf with its side and carries it
  by α (with s = δ_pre = 0.03 m the gripper started inside the blade, and the leaf often
  ended on its trailing side and swung back: docs/sim.md, issue #14).

The gate (motion/screening.py) screens the candidates in decreasing predicted clearance and
keeps the first feasible one.

**The hold pose.** After the push the pushing arm holds the leaf at the end point while the
other arm approaches the target along its approach axis (the line through p_tar along z^B,
Eq. 26). Both tools face along z^B, so their wrists run parallel behind the two TCPs, and
the wrists collide when the holding TCP ends closer to that axis than the two wrist radii
(the RB-Y1's wrist capsules are 0.075 m: an α = 0.08 m push leaves the holding TCP ≈ 0.10 m
from the axis, issue #14). :func:`hold_clear` estimates this cheaply, the holding TCP's
distance from the approach axis (:func:`axis_distance_m`), and where it is below the
clearance it carries the push further along the same direction, just far enough
(:func:`hold_extension_m`, at most to :data:`HOLD_ALPHA_MAX_M` in all), so the held leaf and
the wrist end outside the approaching arm's corridor (the ``*_long`` candidates).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motion.camera import FloatArray, frozen_array
from motion.primitives import Goal, Pose, displaced_point, push_direction

# The gate's push_direction setting: clearing (today's order: edge starts, carried pushes, blade
# starts, sweeps, each by predicted clearance), paper (Eq. 27), ranked (every clearing candidate by
# its calibrated clearance, :func:`calibrated_clearance`).
PUSH_DIRECTIONS = ("clearing", "paper", "ranked")
# Measured Δ visible fraction per unit of predicted clearance, by direction family and start
# (``<family>`` beside the leaf's edge, ``<family>_blade`` inside its box: the ``*_blade`` and
# ``*_sweep`` candidates), fitted through the origin on the 69 distinct pushes logged by the
# seed-13 campaigns of issue #26 (embedded arm, gt, asp; `python benchmarks/clearance_calibration.py
# runs/...`, BENCHMARKS.md "The closed loop after a push"): the edge starts of away, up and up_away
# moved the leaf in 21 of 23 pushes; side_away and the blade starts of side_away and up_away in 4 of 28.
# Families without a logged push keep CALIBRATION_DEFAULT.
CLEARANCE_CALIBRATION = {"away": 0.29, "away_blade": 0.15, "side_away": 0.03, "side_away_blade": 0.0,
                         "up": 0.32, "up_away": 0.53, "up_away_blade": 0.04, "up_blade": 0.24}
CALIBRATION_DEFAULT = 0.2
# The least calibrated clearance (a predicted gain in visible fraction) for which a push is
# "predicted to clear": under ``ranked`` the gate tries the other arm as pusher when the kept
# push of the present one is below it (motion/feasibility.py).
CLEARS_MIN = 0.05
FRONT_STANDOFF_M = 0.02  # δ_front: the clearing push runs this far in front of p_occ [m]
# The pushing gripper's radius plus 5 mm (the embedded gripper capsule is 0.04 m): how far
# beyond the occluder box's edge the clearing push starts [m].
GRIPPER_CLEARANCE_M = 0.045
_MIN_NORM = 1e-6
# Added to the two wrist radii: the least distance [m] of the holding TCP from the other
# arm's approach axis (motion/push.py:hold_clearance_m).
HOLD_MARGIN_M = 0.02
# The longest push a ``*_long`` candidate may make to clear the approach axis [m] (α + the
# extension; 0.20 m keeps the leaf on its petiole's swing, a 0.10-0.16 m blade).
HOLD_ALPHA_MAX_M = 0.20


@dataclass(frozen=True)
class Box2D:
    """An axis-aligned box in the plane ⊥ z^B: centre (u, v) [m] and half sizes [m]."""

    u_m: float
    v_m: float
    half_u_m: float
    half_v_m: float

    @property
    def area_m2(self) -> float:
        return 4.0 * self.half_u_m * self.half_v_m

    def overlap_m2(self, other: Box2D) -> float:
        du = min(self.u_m + self.half_u_m, other.u_m + other.half_u_m) - \
            max(self.u_m - self.half_u_m, other.u_m - other.half_u_m)
        dv = min(self.v_m + self.half_v_m, other.v_m + other.half_v_m) - \
            max(self.v_m - self.half_v_m, other.v_m - other.half_v_m)
        return max(0.0, du) * max(0.0, dv)

    def moved(self, du_m: float, dv_m: float) -> Box2D:
        return Box2D(self.u_m + du_m, self.v_m + dv_m, self.half_u_m, self.half_v_m)


@dataclass(frozen=True)
class PushCandidate:
    """One push direction with its goals and its predicted clearance (a fraction 0..1)."""

    name: str
    v_dir: FloatArray
    precontact: Goal
    end: Goal
    predicted_clearance: float
    avoid_leaf: bool = False  # the path to the pre-contact pose goes around the pushed leaf
    orientation: str = "camera"  # the tool orientation of both poses (motion/tilt.py)


def view_plane_axes(z_base: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(u, w): unit axes of the plane ⊥ z^B; w is the base's up (+z) projected, u = w × z
    (to the robot's left for a forward-looking camera)."""
    z = np.asarray(z_base, dtype=np.float64) / np.linalg.norm(z_base)
    up = np.array([0.0, 0.0, 1.0])
    w = up - (up @ z) * z
    if np.linalg.norm(w) < _MIN_NORM:
        w = np.array([1.0, 0.0, 0.0]) - z[0] * z
    w = w / np.linalg.norm(w)
    return frozen_array(np.cross(w, z)), frozen_array(w)


def box_in_view_plane(p_base: FloatArray, half_width_m: float, half_height_m: float,
                      z_base: FloatArray, cam_base: FloatArray, depth_ref_m: float) -> Box2D:
    """The object's box in view-plane coordinates, scaled by perspective onto the plane at
    ``depth_ref_m`` along z^B from the camera centre ``cam_base`` (a nearer box grows)."""
    u, w = view_plane_axes(z_base)
    rel = np.asarray(p_base, dtype=np.float64) - np.asarray(cam_base, dtype=np.float64)
    depth = float(rel @ np.asarray(z_base))
    s = depth_ref_m / depth if depth > _MIN_NORM else 1.0
    return Box2D(float(rel @ u) * s, float(rel @ w) * s, half_width_m * s, half_height_m * s)


def predicted_clearance(target: Box2D, occluder: Box2D, shift_u_m: float,
                        shift_v_m: float) -> float:
    """Fraction of the target's box the occluder stops covering after the shift (≥ 0)."""
    if target.area_m2 <= 0.0:
        return 0.0
    before = target.overlap_m2(occluder)
    after = target.overlap_m2(occluder.moved(shift_u_m, shift_v_m))
    return max(0.0, (before - after) / target.area_m2)


def _unit(v: FloatArray) -> FloatArray | None:
    n = float(np.linalg.norm(v))
    return None if n < _MIN_NORM else frozen_array(np.asarray(v) / n)


def candidate_directions(p_occ_base: FloatArray, p_tar_base: FloatArray,
                         z_base: FloatArray) -> tuple[tuple[str, FloatArray], ...]:
    """The clearing directions (name, unit vector ⊥ z^B), duplicates removed, in a fixed
    order: away, up_away, up, side_away."""
    u, w = view_plane_axes(z_base)
    d = np.asarray(p_occ_base, dtype=np.float64) - np.asarray(p_tar_base, dtype=np.float64)
    z = np.asarray(z_base) / np.linalg.norm(z_base)
    away = _unit(d - (d @ z) * z)
    side = _unit((d @ u) * u)
    out: list[tuple[str, FloatArray]] = []
    raw: list[tuple[str, FloatArray | None]] = [
        ("away", away), ("up_away", _unit(away + w) if away is not None else None),
        ("up", frozen_array(w)), ("side_away", side)]
    for name, vec in raw:
        if vec is None or any(float(vec @ o) > 0.999 for _, o in out):
            continue
        out.append((name, vec))
    return tuple(out)


def clearing_candidates(p_occ_base: FloatArray, p_tar_base: FloatArray, target: Box2D,
                        occluder: Box2D, z_base: FloatArray, R_ee_base: FloatArray,  # noqa: N803
                        alpha_m: float, precontact_m: float, cam_base: FloatArray | None = None,
                        front_m: float = FRONT_STANDOFF_M,
                        occ_half_m: tuple[float, float] | None = None,
                        clearance_m: float = GRIPPER_CLEARANCE_M) -> tuple[PushCandidate, ...]:
    """Every clearing candidate with its goals, best predicted clearance first (ties keep
    the fixed order of :func:`candidate_directions`).

    ``target`` and ``occluder`` are the two boxes in the view plane at the target's depth
    (:func:`box_in_view_plane`). With ``cam_base`` (the camera centre), the sweep starts on
    the target's view ray at the occluder's depth (the part of the occluder that hides the
    target) and runs δ_pre + α + the occluder centre's offset along d from there, so it
    ends at p_occ + α d for ``away``; without it, it starts at p_occ - s d.
    ``occ_half_m``: the occluder box's half width and height at its own depth [m]; with it
    the start distance is s = max(δ_pre, e_d + ``clearance_m``), e_d = |d·u| hw + |d·w| hh
    (module docstring); without it s = δ_pre.
    """
    u, w = view_plane_axes(z_base)
    z = np.asarray(z_base) / np.linalg.norm(z_base)
    p_occ = np.asarray(p_occ_base, dtype=np.float64)
    start = p_occ
    if cam_base is not None:
        c = np.asarray(cam_base, dtype=np.float64)
        ray = np.asarray(p_tar_base, dtype=np.float64) - c
        depth_tar, depth_occ = float(ray @ z), float((p_occ - c) @ z)
        if depth_tar > _MIN_NORM and depth_occ > _MIN_NORM:
            start = c + ray * (depth_occ / depth_tar)
    scored = []
    for k, (name, d) in enumerate(candidate_directions(p_occ_base, p_tar_base, z_base)):
        gain = predicted_clearance(target, occluder, alpha_m * float(d @ u),
                                   alpha_m * float(d @ w))
        s_m = precontact_m
        if occ_half_m is not None:
            extent = abs(float(d @ u)) * occ_half_m[0] + abs(float(d @ w)) * occ_half_m[1]
            s_m = max(precontact_m, extent + clearance_m)
        length = s_m + alpha_m + max(0.0, float((p_occ - start) @ d))
        p_pre = start - s_m * d - front_m * z
        pre = Goal("push_precontact", Pose(R_ee_base, p_pre))
        end = Goal("push_end", Pose(R_ee_base, displaced_point(p_pre, d, length)))
        scored.append((-round(gain, 6), k, PushCandidate(name, d, pre, end, gain)))
    return tuple(c for _, _, c in sorted(scored, key=lambda t: (t[0], t[1])))


def paper_candidate(p_occ_base: FloatArray, p_tar_base: FloatArray, R_ee_base: FloatArray,  # noqa: N803
                    alpha_m: float, precontact_m: float) -> PushCandidate:
    """The literal Eq. (27)-(28) push as a candidate (pre-contact p_occ - δ_pre v_dir).

    Raises:
        ValueError: the occluder and target centres coincide.
    """
    v = push_direction(p_occ_base, p_tar_base)
    pre = Goal("push_precontact", Pose(R_ee_base, np.asarray(p_occ_base) - precontact_m * v))
    end = Goal("push_end", Pose(R_ee_base, displaced_point(p_occ_base, v, alpha_m)))
    return PushCandidate("paper", v, pre, end, float("nan"))


def axis_distance_m(p_base: FloatArray, p_tar_base: FloatArray, z_base: FloatArray) -> float:
    """Distance [m] of ``p_base`` from the approach axis: the line through the target
    ``p_tar_base`` along z^B (Eq. 26 puts the approach pose on it)."""
    z = np.asarray(z_base, dtype=np.float64) / np.linalg.norm(z_base)
    v = np.asarray(p_base, dtype=np.float64) - np.asarray(p_tar_base, dtype=np.float64)
    return float(np.linalg.norm(v - (v @ z) * z))


def hold_extension_m(p_end_base: FloatArray, p_tar_base: FloatArray, d: FloatArray,
                     z_base: FloatArray, clearance_m: float) -> float:
    """The least extra push length t ≥ 0 [m] along the unit direction d (⊥ z^B) that puts
    the end point at ``clearance_m`` or more from the approach axis: the root of
    |v + t d| = c, v the end point's offset from the axis (0 when it is already there)."""
    z = np.asarray(z_base, dtype=np.float64) / np.linalg.norm(z_base)
    v = np.asarray(p_end_base, dtype=np.float64) - np.asarray(p_tar_base, dtype=np.float64)
    v = v - (v @ z) * z
    dd = np.asarray(d, dtype=np.float64)
    dd = dd - (dd @ z) * z
    n = float(np.linalg.norm(dd))
    if float(np.linalg.norm(v)) >= clearance_m or n < _MIN_NORM:
        return 0.0
    dd = dd / n
    b = float(v @ dd)
    return (-b + float(np.sqrt(b * b - float(v @ v) + clearance_m**2))) / n


def hold_clear(cand: PushCandidate, p_tar_base: FloatArray, z_base: FloatArray,
               clearance_m: float, alpha_m: float, target: Box2D, occluder: Box2D,
               max_alpha_m: float = HOLD_ALPHA_MAX_M) -> PushCandidate | None:
    """``cand`` when its hold pose (the end point) is ``clearance_m`` or more from the
    approach axis; else the same push carried further along its direction until it is
    (named ``<name>_long``, its predicted clearance re-estimated for the longer shift);
    None when that needs a push longer than ``max_alpha_m`` in all."""
    t = hold_extension_m(cand.end.pose.p, p_tar_base, cand.v_dir, z_base, clearance_m)
    if t <= 0.0:
        return cand
    if alpha_m + t > max_alpha_m:
        return None
    u, w = view_plane_axes(z_base)
    d = np.asarray(cand.v_dir)
    shift = alpha_m + t
    gain = predicted_clearance(target, occluder, shift * float(d @ u), shift * float(d @ w))
    end = Goal("push_end", Pose(cand.end.pose.R, displaced_point(cand.end.pose.p, d, t)))
    return PushCandidate(f"{cand.name}_long", cand.v_dir, cand.precontact, end, gain,
                         cand.avoid_leaf)


def calibration_key(name: str) -> str:
    """A candidate's key in :data:`CLEARANCE_CALIBRATION`: its direction family, ``_blade`` for a
    start inside the leaf's box (``side_away_blade_long`` and ``side_away_sweep`` -> ``side_away_blade``)."""
    base = name
    for suffix in ("_long", "_sweep", "_blade"):
        base = base.replace(suffix, "")
    return f"{base}_blade" if ("_blade" in name or "_sweep" in name) else base


def calibrated_clearance(name: str, predicted: float) -> float:
    """The predicted clearance of candidate ``name`` scaled by its family's and start's measured
    gain (:data:`CLEARANCE_CALIBRATION`): the predicted gain in the target's visible fraction."""
    if np.isnan(predicted):
        return 0.0
    return CLEARANCE_CALIBRATION.get(calibration_key(name), CALIBRATION_DEFAULT) * predicted


def predicted_to_clear(name: str, predicted: float) -> bool:
    """Whether candidate ``name`` is predicted to clear the view (:data:`CLEARS_MIN`)."""
    return calibrated_clearance(name, predicted) >= CLEARS_MIN


def clearance_tier(name: str, predicted: float) -> int:
    """``ranked``'s first sort key: 0 an edge start predicted to clear, 1 a start inside the blade
    predicted to clear, 2 a push predicted not to clear. The logged edge starts of away, up and
    up_away moved the leaf in 21 of 23 pushes, the blade starts in 8 of 35, whatever their gain."""
    if not predicted_to_clear(name, predicted):
        return 2
    return 1 if calibration_key(name).endswith("_blade") else 0
