"""The robot's servo executor: an arm link driven into a rigid organ is a safety event."""

from __future__ import annotations

import numpy as np
import pytest
from hand_canopy import hand_scene  # registered by tests/conftest.py

from agrilogic.plan import Action, Plan
from agrilogic.sim.bundle import scene_from_canopy
from agrilogic.sim.executable import look_scene
from agrilogic.sim.execute import ExecConfig
from agrilogic.sim.track import stop_at_waypoints

pytest.importorskip("pinocchio")
pytest.importorskip("ompl")

from agrilogic.sim.robot_plan import Arms, load_arms  # noqa: E402
from agrilogic.sim.robot_servo import RobotServo  # noqa: E402


def _ids(graph: dict) -> dict[int, int]:
    return {o["sim_part"]: o["id"] for o in graph["objects"]}


def test_arm_link_driven_into_a_stem_raises_a_safety_event() -> None:
    # The gate plans an approach 3 cm in front of the fruit in a scene without the front
    # stem; the same joint path is then driven in the scene where that stem stands.
    from motion.feasibility import FeasibilityGate

    close = Arms(FeasibilityGate.create(seed=0, delta_app_m=0.03), load_arms().mjcf)
    free = scene_from_canopy(hand_scene("none"), 160, 90, arms="robot", robot=close.mjcf)
    fruit = _ids(free.graph)[3]
    plan = Plan("harvest", fruit, False, (Action("approach", "primary", fruit),))
    try:
        report = close.gate.screen_plan(plan, look_scene(free.graph))
    finally:
        free.close()
    assert report.feasible
    sim = scene_from_canopy(hand_scene("stem"), 160, 90, arms="robot", robot=close.mjcf)
    try:
        ex = RobotServo(sim, ExecConfig())
        ex.follow("right", stop_at_waypoints(np.asarray(report.actions[0].path.waypoints),
                                             0.8, 3.0))
        ex.wait(0.2)
    finally:
        sim.close()
    hits = [e for e in ex.events if e.kind == "rigid_contact" and e.part_id == 4]
    assert hits and hits[0].arm == "primary" and hits[0].link.startswith("link_right_arm")
    assert hits[0].force_n > 2.0
