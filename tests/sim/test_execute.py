"""Execution: a push displaces a leaf that then swings back; touching a stem is unsafe."""

from __future__ import annotations

import mujoco
import numpy as np
from hand_canopy import hand_scene  # registered by tests/conftest.py

from agrilogic.plan import Action, Plan
from agrilogic.sim.bundle import scene_from_canopy
from agrilogic.sim.executable import look_scene, points_b
from agrilogic.sim.execute import Executor, execute_plan
from motion.primitives import displaced_point, push_direction


def _ids(graph: dict) -> dict[int, int]:
    return {o["sim_part"]: o["id"] for o in graph["objects"]}


def _leaf_angle_rad(sim: object, part: int) -> float:
    model = sim.compiled.model
    j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"leafjoint{part}")
    w = abs(float(sim.data.qpos[model.jnt_qposadr[j]]))
    return 2 * float(np.arccos(min(1.0, w)))


def test_push_displaces_the_leaf_and_it_swings_back() -> None:
    sim = scene_from_canopy(hand_scene("leaf"), 160, 90)
    try:
        ex = Executor(sim)
        pts = points_b(look_scene(sim.graph))
        v = push_direction(pts[4], pts[3])  # Eq. (27); ids equal part ids in this scene
        ex.move("secondary", pts[4] - 0.03 * v, 0.3, foliage=False)
        ex.move("secondary", np.asarray(displaced_point(pts[4], v, 0.08)), 0.1, foliage=True)
        assert _leaf_angle_rad(sim, 4) > 0.3  # held aside by the secondary tip
        assert not ex.events
        ex.retract("secondary")
        ex.wait(2.0)
        assert _leaf_angle_rad(sim, 4) < 0.02  # the spring brought it back
    finally:
        sim.close()


def test_cooperative_plan_clears_the_view_and_succeeds() -> None:
    sim = scene_from_canopy(hand_scene("leaf"), 160, 90)
    ids = _ids(sim.graph)
    plan = Plan("harvest", ids[3], True, (Action("push", "secondary", ids[4], 0.08),
                                          Action("approach", "primary", ids[3])))
    try:
        out = execute_plan(sim, plan)
    finally:
        sim.close()
    assert out.outcome == "success_safe", out.to_json()
    assert out.visible_fraction_after > out.visible_fraction_before
    assert 0 < out.time_s < 10


def test_pushing_into_a_stem_raises_a_safety_event() -> None:
    sim = scene_from_canopy(hand_scene("stem"), 160, 90)
    ids = _ids(sim.graph)
    plan = Plan("harvest", ids[3], True, (Action("push", "secondary", ids[4], 0.08),))  # invalid, executed all the same
    try:
        out = execute_plan(sim, plan)
    finally:
        sim.close()
    assert out.safety_risk
    assert any(e.kind == "rigid_contact" and e.part_id == 4 for e in out.events)


def test_bad_plans_abort_with_reasons() -> None:
    sim = scene_from_canopy(hand_scene("none"), 160, 90)
    try:
        out = execute_plan(sim, Plan("harvest", 99, False, (Action("approach", "left", 99),
                                                             Action("wave", "primary", 1))))
        empty = execute_plan(sim, Plan("idle", None, False, ()))
    finally:
        sim.close()
    assert out.aborted and out.outcome == "abort" and not out.success
    text = " ".join(out.abort_reasons)
    assert "unknown arm 'left'" in text and "object 99" in text and "'wave'" in text
    assert empty.aborted


def test_the_executor_acts_on_the_scene_it_is_handed_and_leaves_the_simulations_own() -> None:
    """A trial hands the perceived scene (its ids) as a typed argument: nothing is swapped into
    ``sim.graph``. Here the handed scene renumbers the objects (id + 100)."""
    sim = scene_from_canopy(hand_scene("leaf"), 160, 90)
    ids = _ids(sim.graph)
    raw = dict(sim.graph)
    shifted = {**raw, "relations": [], "objects": [{**o, "id": o["id"] + 100} for o in raw["objects"]]}
    plan = Plan("harvest", ids[3] + 100, True, (Action("push", "secondary", ids[4] + 100, 0.08),
                                                Action("approach", "primary", ids[3] + 100)))
    graph_before = sim.graph
    try:
        out = execute_plan(sim, plan, scene=look_scene(shifted))
        missing = execute_plan(sim, plan)  # on the simulation's own ids the objects are not there
    finally:
        sim.close()
    assert out.outcome == "success_safe", out.to_json()
    assert missing.aborted and "is not in the scene" in missing.abort_reasons[0]
    assert sim.graph is graph_before
