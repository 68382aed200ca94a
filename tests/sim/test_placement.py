"""Cart placement (agrilogic/sim/placement.py): offsets and a reference
target out of reach at the default stop that the parked cart brings into the workspace."""

from __future__ import annotations

import numpy as np
import pytest
from hand_canopy import HAND_FRUIT_B, hand_scene  # registered by tests/conftest.py

from agrilogic.sim.canopy import place_canopy
from agrilogic.sim.placement import (
    DEPTH_MAX_M,
    LATERAL_MAX_M,
    MIN_STEP_M,
    RAIL_STEP_M,
    cart_offsets,
    park_cart,
)

CENTRES = {"right": np.array([0.52, -0.27, 1.17]), "left": np.array([0.52, 0.27, 1.17])}


def test_cart_offsets_aim_at_the_acting_arm_and_stay_within_the_cart_bounds() -> None:
    target = np.array([0.90, 0.0, 1.15])  # approach pose at x = 0.80: too far
    single = cart_offsets(target, False, CENTRES, 0.10)
    assert [o.anchor for o in single][:3] == ["primary", "secondary", "midline"]
    assert single[0].dy_m == pytest.approx(-0.27) and single[0].dx_m == -DEPTH_MAX_M
    coop = cart_offsets(target, True, CENTRES, 0.10)
    assert coop[0].anchor == "midline" and coop[0].dy_m == pytest.approx(0.0)
    far = cart_offsets(np.array([0.62, 0.9, 1.15]), False, CENTRES, 0.10)
    assert all(abs(o.dy_m) <= LATERAL_MAX_M and abs(o.dx_m) <= DEPTH_MAX_M for o in far)
    # a stop within MIN_STEP_M of the default (or of an earlier one) is not proposed again
    assert cart_offsets(np.array([0.62, -0.27, 1.17]), False, CENTRES, 0.10)[0].anchor == \
        "secondary"


def test_after_the_anchors_the_cart_rolls_along_the_rail_nearest_stops_first() -> None:
    stops = cart_offsets(np.array([0.90, 0.0, 1.15]), False, CENTRES, 0.10)
    rail = [o for o in stops if o.anchor == "rail"]
    assert [o.anchor for o in stops[:3]] == ["primary", "secondary", "midline"]
    assert all(o.anchor == "rail" for o in stops[3:]) and rail
    # at the first anchor's distance, every RAIL_STEP_M along the row, the smallest roll first
    assert all(o.dx_m == pytest.approx(stops[0].dx_m) for o in rail)
    assert [abs(o.dy_m) for o in rail] == sorted(abs(o.dy_m) for o in rail)
    assert {round(o.dy_m, 2) for o in rail} == {-0.2, -0.1, 0.1, 0.2}  # ±0.3: beside ±0.27
    assert max(abs(o.dy_m) for o in stops) <= LATERAL_MAX_M
    assert all(abs(o.dy_m / RAIL_STEP_M - round(o.dy_m / RAIL_STEP_M)) < 1e-9 for o in rail)
    # no stop repeats another (or the default) within MIN_STEP_M
    pts = [np.zeros(2)] + [np.array([o.dx_m, o.dy_m]) for o in stops]
    assert all(np.linalg.norm(a - b) >= MIN_STEP_M for i, a in enumerate(pts) for b in pts[:i])


def test_a_target_out_of_reach_at_the_default_stop_is_reachable_from_the_parked_cart() -> None:
    pytest.importorskip("pinocchio")
    from agrilogic.sim.bundle import scene_from_canopy
    from agrilogic.sim.robot_plan import load_arms

    arms = load_arms(None)  # the embedded dual-arm model
    shift = 0.88 - float(HAND_FRUIT_B[0])  # the fruit 0.88 m ahead: its approach pose too far
    far = place_canopy(hand_scene("none"), shift, 0.0)

    def build(p: tuple[float, float]):  # noqa: ANN202
        return scene_from_canopy(place_canopy(far, *p), 320, 180, arms="robot",
                                 robot=arms.mjcf, gate=arms.gate)

    scene = build((0.0, 0.0))
    try:
        assert scene.labels["task"] == "harvest" and scene.labels["reference_feasible"] is False
        placed, stops = park_cart(scene, build,
                                  lambda s: s.labels.get("reference_feasible") is True, arms.gate,
                                  why=lambda s: f"feasible {s.labels.get('reference_feasible')}")
    finally:
        scene.close()
    assert placed is not None and stops and stops[-1].kept
    # every stop before the kept one says why it was not kept; the kept one is the placement
    assert all(not s.kept and s.why == "feasible False" for s in stops[:-1])
    assert stops[-1].to_json() == {**placed.labels["placement"], "kept": True, "why": ""}
    try:
        off = placed.labels["placement"]
        assert off["dx_m"] < 0  # the cart moved closer to the row
        assert placed.graph["sim"]["placement_m"] == pytest.approx(
            [shift + off["dx_m"], off["dy_m"]], abs=1e-3)
        # the ground truth saw the moved row: the fruit's camera-frame position changed
        fruit = next(o for o in placed.graph["objects"] if o["class"] == "fruit")
        assert fruit["center_3d"][2] < shift + 0.6 - 0.02
    finally:
        placed.close()
