"""The approach alone's access, on the canopy as drawn (agrilogic/sim/approach_access.py)."""

from __future__ import annotations

import numpy as np
import pytest
from hand_canopy import hand_scene  # registered by tests/conftest.py

from agrilogic.sim.approach_access import approach_alone, approach_point_m
from agrilogic.sim.bundle import scene_from_canopy


def test_approach_point_is_eq_26_in_front_of_the_target_along_the_optical_axis() -> None:
    t = np.eye(4)
    t[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]  # optical axis = base x
    t[:3, 3] = [0.1, 0.0, 1.2]
    graph = {"camera": {"T_base_camera": t.tolist()},
             "objects": [{"id": 7, "class": "fruit", "center_3d": [0.0, 0.0, 0.5]}]}
    assert np.allclose(approach_point_m(graph, 7), [0.5, 0.0, 1.2])  # 0.6 m out, minus Δ_app 0.10
    assert np.allclose(approach_point_m(graph, 7, 0.2), [0.4, 0.0, 1.2])
    with pytest.raises(KeyError):
        approach_point_m(graph, 8)


@pytest.mark.parametrize(("plate", "blocked"), [("none", False), ("leaf", True)])
def test_the_leaf_plate_in_front_of_the_fruit_blocks_the_approach_alone(plate: str, blocked: bool) -> None:
    sim = scene_from_canopy(hand_scene(plate, "red"), 160, 90)
    try:
        checks = approach_alone(sim.canopy, sim.compiled, sim.data, sim.graph)
        fruit = next(int(o["id"]) for o in sim.graph["objects"] if o["class"] == "fruit")
    finally:
        sim.close()
    assert set(checks) == {fruit} and checks[fruit].rays == 9
    assert (checks[fruit].leaf_blocked > 0) is blocked
    assert sim.labels["approach_access"] == checks[fruit].to_json()
