"""The clearing push's geometry (motion/clearing.py): directions ⊥ the approach axis, away
from the target, the predicted clearance, the pre-contact point in front of the leaf, and the
hold pose carried out of the other arm's approach corridor."""

from __future__ import annotations

import numpy as np
import pytest

from motion.clearing import (
    Box2D,
    PushCandidate,
    axis_distance_m,
    box_in_view_plane,
    candidate_directions,
    clearing_candidates,
    hold_clear,
    hold_extension_m,
    paper_candidate,
    predicted_clearance,
    view_plane_axes,
)
from motion.primitives import Goal, Pose, camera_facing_rotation

Z = np.array([1.0, 0.0, 0.0])  # the sim's chest camera looks along +x of the base
R = camera_facing_rotation(Z)
TAR = np.array([0.70, 0.00, 1.10])
OCC = np.array([0.58, 0.03, 1.11])  # a leaf 0.12 m in front, a little left and up
CAM = np.array([0.10, 0.00, 1.10])  # the chest camera centre


def test_view_plane_axes_are_orthonormal_and_perpendicular_to_z() -> None:
    u, w = view_plane_axes(Z)
    assert np.allclose(w, [0, 0, 1]) and np.allclose(u, [0, 1, 0])
    assert abs(float(u @ Z)) < 1e-12 and abs(float(w @ Z)) < 1e-12


def test_directions_are_perpendicular_to_the_approach_axis_and_away_from_the_target() -> None:
    dirs = dict(candidate_directions(OCC, TAR, Z))
    assert list(dirs) == ["away", "up_away", "up", "side_away"]
    for d in dirs.values():
        assert abs(float(d @ Z)) < 1e-9 and float(np.linalg.norm(d)) == pytest.approx(1.0)
        assert float(d @ (OCC - TAR)) >= 0.0  # never back towards the target
    assert dirs["side_away"] == pytest.approx([0, 1, 0])


def test_predicted_clearance_is_the_uncovered_share_of_the_target_box() -> None:
    target, leaf = Box2D(0.0, 0.0, 0.02, 0.02), Box2D(0.0, 0.0, 0.05, 0.05)
    assert predicted_clearance(target, leaf, 0.0, 0.0) == 0.0
    assert predicted_clearance(target, leaf, 0.10, 0.0) == pytest.approx(1.0)
    assert predicted_clearance(target, leaf, 0.05, 0.0) == pytest.approx(0.5)
    # a nearer box grows when scaled onto the target's depth plane (perspective)
    near = box_in_view_plane(OCC, 0.05, 0.04, Z, CAM, 0.60)
    assert near.half_u_m == pytest.approx(0.05 * 0.60 / 0.48)


def test_candidates_are_sorted_by_predicted_clearance_and_stay_in_front_of_the_leaf() -> None:
    target = box_in_view_plane(TAR, 0.03, 0.03, Z, CAM, 0.60)
    leaf = box_in_view_plane(OCC, 0.05, 0.04, Z, CAM, 0.60)
    cands = clearing_candidates(OCC, TAR, target, leaf, Z, R, 0.08, 0.03)
    gains = [c.predicted_clearance for c in cands]
    assert gains == sorted(gains, reverse=True) and gains[0] > 0.0
    for c in cands:  # δ_front = 0.02 m on the camera side of the leaf, both ends
        assert c.precontact.pose.p[0] == pytest.approx(OCC[0] - 0.02)
        assert c.end.pose.p[0] == pytest.approx(OCC[0] - 0.02)
        assert float(np.linalg.norm(c.end.pose.p - c.precontact.pose.p)) == pytest.approx(0.11)
    swept = clearing_candidates(OCC, TAR, target, leaf, Z, R, 0.08, 0.03, CAM)
    away = next(c for c in swept if c.name == "away")  # from the target's view ray ...
    assert away.precontact.pose.p[1] < 0.0  # ... δ_pre before it ...
    assert np.allclose(away.end.pose.p, OCC + 0.08 * away.v_dir - [0.02, 0, 0])  # ... to Eq. 28


def test_paper_candidate_is_eq27() -> None:
    c = paper_candidate(OCC, TAR, R, 0.08, 0.03)
    v = (OCC - TAR) / np.linalg.norm(OCC - TAR)
    assert np.allclose(c.v_dir, v) and np.allclose(c.end.pose.p, OCC + 0.08 * v)
    assert np.allclose(c.precontact.pose.p, OCC - 0.03 * v)  # towards the target


def test_with_the_leaf_box_the_push_starts_beside_its_edge_and_still_ends_at_eq28() -> None:
    """The gripper starts e_d + GRIPPER_CLEARANCE_M from the leaf centre (e_d: the box's half
    extent along d), outside the blade, and ends at p_occ + α d (Eq. 28) as before."""
    from motion.clearing import GRIPPER_CLEARANCE_M

    target = box_in_view_plane(TAR, 0.03, 0.03, Z, CAM, 0.60)
    leaf = box_in_view_plane(OCC, 0.05, 0.04, Z, CAM, 0.60)
    plain = {c.name: c for c in clearing_candidates(OCC, TAR, target, leaf, Z, R, 0.08, 0.03)}
    edge = {c.name: c for c in clearing_candidates(OCC, TAR, target, leaf, Z, R, 0.08, 0.03,
                                                   occ_half_m=(0.05, 0.04))}
    assert plain.keys() == edge.keys()
    u, w = view_plane_axes(Z)
    for name, c in edge.items():
        e_d = abs(float(c.v_dir @ u)) * 0.05 + abs(float(c.v_dir @ w)) * 0.04
        start = max(0.03, e_d + GRIPPER_CLEARANCE_M)
        front = OCC - [0.02, 0, 0]
        assert np.allclose(c.precontact.pose.p, front - start * c.v_dir)
        assert np.allclose(c.end.pose.p, plain[name].end.pose.p)  # the same end point
        assert c.predicted_clearance == plain[name].predicted_clearance
    assert edge["up"].precontact.pose.p[2] == pytest.approx(OCC[2] - 0.04 - GRIPPER_CLEARANCE_M)


def _cand(end: np.ndarray, d: np.ndarray) -> PushCandidate:
    pre = Goal("push_precontact", Pose(R, end - 0.1 * d))
    return PushCandidate("up", d, pre, Goal("push_end", Pose(R, end)), 0.5)


def test_axis_distance_is_perpendicular_to_the_approach_axis() -> None:
    # depth (x) does not count, only the offset in the view plane
    assert axis_distance_m(TAR + np.array([-0.3, 0.06, 0.08]), TAR, Z) == pytest.approx(0.10)


def test_hold_extension_reaches_the_clearance_along_the_push_direction() -> None:
    up = np.array([0.0, 0.0, 1.0])
    end = TAR + np.array([-0.12, 0.06, 0.08])  # the hold TCP 0.10 m from the axis
    t = hold_extension_m(end, TAR, up, Z, 0.17)
    assert axis_distance_m(end + t * up, TAR, Z) == pytest.approx(0.17)
    assert t > 0.0
    assert hold_extension_m(end, TAR, up, Z, 0.09) == 0.0  # already clear


def test_hold_clear_keeps_far_holds_carries_near_ones_further_and_caps_the_push() -> None:
    up = np.array([0.0, 0.0, 1.0])
    t_box, o_box = Box2D(0.0, 0.0, 0.03, 0.03), Box2D(0.03, 0.02, 0.05, 0.08)
    far = _cand(TAR + np.array([-0.12, 0.0, 0.20]), up)
    assert hold_clear(far, TAR, Z, 0.17, 0.08, t_box, o_box) is far
    near = _cand(TAR + np.array([-0.12, 0.06, 0.08]), up)
    held = hold_clear(near, TAR, Z, 0.17, 0.08, t_box, o_box)
    assert held is not None and held.name == "up_long"
    assert axis_distance_m(held.end.pose.p, TAR, Z) == pytest.approx(0.17)
    assert np.allclose(held.precontact.pose.p, near.precontact.pose.p)  # same start
    assert held.predicted_clearance >= predicted_clearance(t_box, o_box, 0.0, 0.08)
    # the extension (≈0.078 m) on top of α = 0.08 m exceeds a 0.15-m cap: no candidate
    assert hold_clear(near, TAR, Z, 0.17, 0.08, t_box, o_box, max_alpha_m=0.15) is None


def test_calibrated_clearance_scales_by_the_measured_family_and_start_gain() -> None:
    from motion.clearing import (
        CALIBRATION_DEFAULT,
        CLEARANCE_CALIBRATION,
        PUSH_DIRECTIONS,
        calibrated_clearance,
        calibration_key,
    )

    assert PUSH_DIRECTIONS == ("clearing", "paper", "ranked")
    assert calibrated_clearance("away", 0.5) == CLEARANCE_CALIBRATION["away"] * 0.5
    assert calibrated_clearance("away_long", 0.5) == calibrated_clearance("away", 0.5)
    assert calibration_key("up_away_blade_long") == "up_away_blade" == calibration_key("up_away_sweep")
    assert calibrated_clearance("up_away_blade_long", 1.0) == CLEARANCE_CALIBRATION["up_away_blade"]
    assert calibrated_clearance("away_sweep", 1.0) == CLEARANCE_CALIBRATION["away_blade"]
    # the logged order: an edge start away or up beats any sideways or up_away blade start
    for good in ("away", "up", "up_away"):
        for bad in ("side_away", "side_away_blade", "up_away_blade", "side_away_sweep"):
            assert calibrated_clearance(good, 0.6) > calibrated_clearance(bad, 1.0), (good, bad)
    assert calibrated_clearance("down", 1.0) == CALIBRATION_DEFAULT
    assert calibrated_clearance("paper", float("nan")) == 0.0


def test_pushes_that_never_moved_the_leaf_are_predicted_not_to_clear() -> None:
    from motion.clearing import predicted_to_clear

    assert predicted_to_clear("away", 0.6) and predicted_to_clear("up_away_long", 0.5)
    assert not predicted_to_clear("side_away", 1.0) and not predicted_to_clear("side_away_blade_long", 1.0)
    assert not predicted_to_clear("up_away_blade", 1.0) and not predicted_to_clear("paper", float("nan"))


def test_ranked_tiers_put_edge_starts_that_clear_before_blade_starts_and_those_before_the_rest() -> None:
    from motion.clearing import clearance_tier

    assert clearance_tier("away", 0.6) == 0 == clearance_tier("up_long", 0.5)
    assert clearance_tier("up_blade", 1.0) == 1 == clearance_tier("away_sweep", 1.0)  # a higher gain than away's
    assert clearance_tier("side_away", 1.0) == 2 == clearance_tier("up_away_blade_long", 1.0)
