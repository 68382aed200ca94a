"""The no-push counterfactual: the approach alone, in a copy of the scene
(agrilogic/eval/trial/counterfactual.py)."""

from __future__ import annotations

import dataclasses

from hand_canopy import hand_scene  # registered by tests/conftest.py

from agrilogic.eval.trial.counterfactual import add_no_push, no_push_counterfactual, no_push_plan
from agrilogic.eval.trial.resources import Modules
from agrilogic.plan import Action, Plan
from agrilogic.sim.bundle import scene_from_canopy
from agrilogic.sim.executable import look_scene
from agrilogic.sim.execute import ExecConfig


def _plan(target: int, leaf: int | None) -> Plan:
    pushes = () if leaf is None else (Action("push", "secondary", leaf, 0.08),)
    return Plan("harvest", target, leaf is not None, (*pushes, Action("approach", "primary", target)))


def test_no_push_plan_drops_the_pushes_and_the_cooperation() -> None:
    assert no_push_plan(_plan(1, 2)) == _plan(1, None)
    assert no_push_plan(_plan(1, None)) is None and no_push_plan(None) is None
    only_push = dataclasses.replace(_plan(1, 2), actions=_plan(1, 2).actions[:1])
    assert no_push_plan(only_push) is None  # nothing left to approach


def test_the_counterfactual_runs_in_a_copy_and_leaves_the_trial_scene_untouched() -> None:
    sim = scene_from_canopy(hand_scene("leaf", "red"), 160, 90)
    try:
        objs = {o["class"]: int(o["id"]) for o in sim.graph["objects"]}
        plan = _plan(objs["fruit"], objs["leaf"])
        qpos = sim.data.qpos.copy()
        found = no_push_counterfactual(sim, plan, look_scene(sim.graph), None, ExecConfig())
        assert float(sim.data.time) == 0.0 and (sim.data.qpos == qpos).all()  # the trial's scene did not move
    finally:
        sim.close()
    assert found is not None and found["plan"] == _plan(objs["fruit"], None).to_json()
    assert found["executed"] is True and found["reached"] is True and found["exec_time_s"] > 0
    assert found["outcome"] in ("success_safe", "success_with_safety_risk", "failure")


def test_hook_adds_no_push_only_to_an_executed_plan_that_pushes() -> None:
    sim = scene_from_canopy(hand_scene("leaf", "red"), 160, 90)
    try:
        objs = {o["class"]: int(o["id"]) for o in sim.graph["objects"]}
        modules = Modules()
        done = {"executed": True, "success": False}
        scene = look_scene(sim.graph)
        with_push = add_no_push(done, sim, _plan(objs["fruit"], objs["leaf"]), scene, None, ExecConfig(), modules)
        alone = add_no_push(done, sim, _plan(objs["fruit"], None), scene, None, ExecConfig(), modules)
        aborted = add_no_push({"executed": False}, sim, _plan(objs["fruit"], objs["leaf"]), scene, None,
                              ExecConfig(), modules)
    finally:
        sim.close()
    assert "no_push" in with_push and "no_push" not in done
    assert alone is done and aborted == {"executed": False}
    assert "no_push" in modules.modules
