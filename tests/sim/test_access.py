"""The access success rule (agrilogic/sim/access.py): rays from the gripper to the target."""

from __future__ import annotations

import numpy as np
import pytest
from hand_canopy import hand_scene  # registered by tests/conftest.py

from agrilogic.plan import Action, Plan
from agrilogic.sim.access import push_succeeded, surface_points
from agrilogic.sim.bundle import scene_from_canopy
from agrilogic.sim.execute import execute_plan

pytest.importorskip("pinocchio")
pytest.importorskip("ompl")

from agrilogic.sim.robot_plan import Arms, load_arms  # noqa: E402


@pytest.fixture(scope="module")
def arms() -> Arms:
    return load_arms(None, seed=0)


def _approach(sim: object, part: int) -> Plan:
    ids = {o["sim_part"]: o["id"] for o in sim.graph["objects"]}  # type: ignore[attr-defined]
    return Plan("harvest", ids[part], False, (Action("approach", "primary", ids[part]),))


def test_surface_points_face_the_gripper() -> None:
    pts = surface_points(np.zeros(3), 0.03, np.array([-1.0, 0.0, 0.0]))
    assert pts.shape == (9, 3) and np.allclose(pts[0], [-0.029, 0, 0])
    assert all(p[0] < 0 for p in pts)  # the hemisphere towards the gripper


def test_push_margin() -> None:
    assert push_succeeded(0.60, 0.71, 0.10) and not push_succeeded(0.60, 0.65, 0.10)
    assert push_succeeded(0.95, 1.0, 0.10) and not push_succeeded(None, 1.0, 0.10)


def test_approach_through_an_unpushed_leaf_fails_under_the_access_rule(arms: Arms) -> None:
    """The arm reaches the access pose, but the leaf still hangs between the gripper and the
    fruit: the old rule (no push, every action reached) called it a success."""
    sim = scene_from_canopy(hand_scene("leaf"), 160, 90, arms="robot", robot=arms.mjcf)
    try:
        out = execute_plan(sim, _approach(sim, 3), gate=arms.gate)
    finally:
        sim.close()
    assert not out.aborted and all(a.reached for a in out.actions), out.to_json()
    assert out.access is not None and out.access.leaf_blocked > 0 and not out.access.clear
    assert out.success_rule == "access" and out.success_visible_fraction_rule is True
    assert not out.success and out.outcome == "failure"


def test_approach_in_the_open_succeeds(arms: Arms) -> None:
    sim = scene_from_canopy(hand_scene("none"), 160, 90, arms="robot", robot=arms.mjcf)
    try:
        out = execute_plan(sim, _approach(sim, 3), gate=arms.gate)
    finally:
        sim.close()
    assert out.access is not None and out.access.clear and out.access.leaf_blocked == 0
    assert out.success and out.to_json()["access"]["rays"] == 9
