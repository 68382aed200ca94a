"""A look after every push (agrilogic/sim/push_loop.py): each push measured, and the closed loop's
revisions verified by clingo and screened by the gate before an arm moves."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hand_canopy import hand_scene  # registered by tests/conftest.py

from agrilogic.eval.trial.spec import GT_K_REL
from agrilogic.facts import build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.plan import Action, Plan
from agrilogic.scene import scene_from_json
from agrilogic.sim.bundle import build_scene, scene_from_canopy
from agrilogic.sim.execute import execute_plan
from agrilogic.sim.push_loop import LoopConfig, part_geoms
from agrilogic.sim.revise import ClingoReviser, revision_verifier
from agrilogic.verify import Verifier
from motion.clearing import FRONT_STANDOFF_M

pytest.importorskip("pinocchio")
pytest.importorskip("ompl")

from agrilogic.sim.robot_plan import Arms, load_arms  # noqa: E402


@pytest.fixture(scope="module")
def arms() -> Arms:
    return load_arms(None, seed=0)


def _ids(sim: Any) -> dict[int, int]:
    return {int(o["sim_part"]): int(o["id"]) for o in sim.graph["objects"]}


def _plan(sim: Any, displacement: float | None = None) -> Plan:
    ids = _ids(sim)
    return Plan("harvest", ids[3], True, (Action("push", "secondary", ids[4], displacement),
                                          Action("approach", "primary", ids[3])))


def _facts(sim: Any) -> Any:
    return build_facts(scene_from_json(sim.graph, str(sim.graph["scene_id"])), AdmissionConfig(k_rel=GT_K_REL))


def _run(arms: Arms, plan_of: Any, loop: Any = None, ghost: bool = False, hook: Any = None,
         seeded: bool = False) -> Any:
    # ripe_leaf_occluded seed 5: the gate's push (away) carries the leaf 0.12 m and clears 9 of 9 rays
    sim = (build_scene(5, "ripe_leaf_occluded", 320, 180, arms="robot", robot=arms.mjcf) if seeded
           else scene_from_canopy(hand_scene("leaf"), 160, 90, arms="robot", robot=arms.mjcf))
    try:
        plan = plan_of(sim)
        if ghost:  # the pushed leaf passes through everything: no push can touch it
            part = next(int(o["sim_part"]) for o in sim.graph["objects"]
                        if o["id"] == plan.actions[0].object_id)
            for g in part_geoms(sim, part):
                sim.compiled.model.geom_contype[g] = 0
                sim.compiled.model.geom_conaffinity[g] = 0
        return execute_plan(sim, plan, gate=arms.gate, loop=loop(sim, plan) if loop else None,
                            on_executor=hook)
    finally:
        sim.close()


def _labelled(sim: Any) -> Plan:
    lab = sim.labels
    return Plan("harvest", lab["target_id"], True, (Action("push", "secondary", lab["flexible_occluders"][0]),
                                                    Action("approach", "primary", lab["target_id"])))


def test_every_push_is_measured_contact_displacement_and_access(arms: Arms) -> None:
    out = _run(arms, _labelled, seeded=True)
    assert not out.aborted and len(out.pushes) == 1, out.to_json()
    p = out.pushes[0]
    assert p["contact_occluder"] is True and p["contact_occluder_steps"] > 0
    assert p["contact_occluder_peak_n"] > 0.01
    assert p["occluder_displacement_m"] > 0.02
    assert p["visible_fraction_after"] > p["visible_fraction_before"]
    assert p["access_rays_total"] == 9 and p["access_rays_blocked_before"] > 0
    assert p["access_rays_clear_after"] is True
    assert p["direction"] and p["revision"] == 0
    assert isinstance(p["tool_front_of_occluder_m"], float) and abs(p["tool_front_of_occluder_m"]) < 0.1
    assert out.loop["protocol"] == "single" and out.loop["observations"] == 1


def test_a_push_that_never_touches_the_leaf_is_recorded_as_such(arms: Arms) -> None:
    """The same push with the leaf made a ghost: the arm reaches every pose, the leaf stays."""
    out = _run(arms, _labelled, ghost=True, seeded=True)
    p = out.pushes[0]
    assert all(a.reached for a in out.actions)
    assert p["contact_occluder"] is False and p["contact_occluder_steps"] == 0
    assert p["contact_occluder_peak_n"] == 0.0
    assert p["contact_occluder_path"] is False and p["occluder_displacement_m"] < 0.001
    assert p["visible_fraction_after"] == p["visible_fraction_before"]
    assert p["access_rays_blocked_after"] == p["access_rays_blocked_before"] > 0


def test_a_push_of_the_hand_scene_misses_its_leaf(arms: Arms) -> None:
    """The hand scene's plate faces the camera: the push runs in front of it and never meets it."""
    out = _run(arms, _plan)
    p = out.pushes[0]
    assert p["contact_occluder"] is False and p["occluder_displacement_m"] < 0.001
    assert p["access_rays_clear_before"] is False and p["access_rays_clear_after"] is False
    assert not out.success and out.success_rule == "access"
    # why: the push starts δ_front in front of the thin plate's centre along the camera axis and
    # stays at that depth (motion/clearing.py FRONT_STANDOFF_M), so the tool passes in front of it
    assert p["tool_front_of_occluder_m"] == pytest.approx(FRONT_STANDOFF_M, abs=0.006)


def _closed(verifier: Any, max_pushes: int = 3) -> Any:
    def make(sim: Any, plan: dict[str, Any]) -> LoopConfig:
        return LoopConfig("closed", max_pushes, ClingoReviser(verifier, _facts(sim), plan))
    return make


def test_a_push_that_leaves_the_target_hidden_is_revised_and_the_second_push_clears(arms: Arms) -> None:
    """ripe_leaf_occluded seed 8: the gate's first direction (side_away) leaves 7 of 9 access rays on
    the leaf; the look sees it, clingo accepts push-push-approach, the gate screens another
    direction (up) from the arms' joints, and it clears the view."""
    def scene() -> Any:
        return build_scene(8, "ripe_leaf_occluded", 320, 180, arms="robot", robot=arms.mjcf)

    sim = scene()
    try:
        plan = _labelled(sim)
        single = execute_plan(sim, plan, gate=arms.gate)
    finally:
        sim.close()
    assert single.pushes[0]["clear_after"] is False and not single.success  # open loop: it fails
    sim = scene()
    try:
        plan = _labelled(sim)
        out = execute_plan(sim, plan, gate=arms.gate, loop=LoopConfig(
            "closed", 3, ClingoReviser(revision_verifier((), (), 3), _facts(sim), plan)))
    finally:
        sim.close()
    assert [p["clear_after"] for p in out.pushes] == [False, True], out.to_json()
    assert out.pushes[0]["direction"] != out.pushes[1]["direction"]  # the tried direction went last
    assert out.pushes[1]["revision"] == 1 and out.pushes[1]["access_rays_blocked_after"] == 0
    rev = out.loop["revisions"]
    assert len(rev) == 1 and rev[0]["verdict"] == "accepted" and rev[0]["verified"] and rev[0]["screened"]
    assert [a["primitive"] for a in rev[0]["plan"]["actions"]] == ["push", "push", "approach"]
    assert [a.primitive for a in out.actions] == ["push", "push", "approach"]
    assert out.loop["end"] == "clear" and out.loop["extra_time_s"] > 0 and out.loop["observations"] == 2
    assert out.success and out.success_rule == "approach_access" and out.access is not None and out.access.clear


def test_a_revision_clingo_rejects_never_moves_an_arm(arms: Arms) -> None:
    seen: dict[str, Any] = {}

    class Watching(ClingoReviser):
        def __call__(self, executed: Any, blocking: Any, graph: Any) -> Any:
            ex = seen["ex"]
            seen["q"] = {s: ex.q(s) for s in ("left", "right")}
            return super().__call__(executed, blocking, graph)

    def make(sim: Any, plan: dict[str, Any]) -> LoopConfig:  # the single-shot rules: each leaf once
        return LoopConfig("closed", 3, Watching(Verifier(), _facts(sim), plan))

    out = _run(arms, _plan, make, hook=lambda ex: seen.update(ex=ex))
    assert out.loop["end"] == "revision_rejected" and not out.success
    assert out.loop["revisions"][0]["violations"] == ["repeated_push"]
    assert [a.primitive for a in out.actions] == ["push"]  # no approach, no second push
    ex = seen["ex"]
    for s in ("left", "right"):
        assert np.allclose(ex.q(s), seen["q"][s], atol=1e-9)
    assert any("rejected by the verifier" in r for r in out.loop_reasons)


def test_max_pushes_ends_the_trial_before_the_approach(arms: Arms) -> None:
    out = _run(arms, _plan, _closed(revision_verifier((), (), 1), max_pushes=1))
    assert out.loop["end"] == "max_pushes" and [a.primitive for a in out.actions] == ["push"]
    assert not out.success


def test_at_max_pushes_approach_runs_the_screened_approach_and_says_it_was_uncleared(arms: Arms) -> None:
    """--at-max-pushes approach: the hand scene's push leaves the rays blocked; at --max-pushes 1
    the primary arm approaches anyway, and the record says so (the default stops: test above)."""
    def make(sim: Any, plan: dict[str, Any]) -> LoopConfig:
        return LoopConfig("closed", 1, ClingoReviser(revision_verifier((), (), 1), _facts(sim), plan),
                          at_max_pushes="approach")

    out = _run(arms, _plan, make)
    assert [a.primitive for a in out.actions] == ["push", "approach"], out.to_json()
    assert out.loop["end"] == "max_pushes" and out.loop["approached_uncleared"] is True
    assert out.loop["at_max_pushes"] == "approach" and out.loop["revisions"] == []
    assert not out.loop_reasons and out.access is not None
    assert out.success_approach_access_rule == (all(a.reached for a in out.actions) and out.access.clear)
    stop = _run(arms, _plan, _closed(revision_verifier((), (), 1), max_pushes=1))
    assert "approached_uncleared" not in stop.loop and "at_max_pushes" not in stop.loop


def test_a_revision_may_give_the_push_to_the_other_arm_and_the_arms_swap_roles(
        arms: Arms, monkeypatch: pytest.MonkeyPatch) -> None:
    """ranked + AdmissionConfig.clearing_pusher in a revision: the left arm's next push made to predict no
    gain, the revision is screened with the right arm as pusher; it pushes while the left arm holds,
    then the left arm approaches (the hand scene: every push misses its leaf, test above; the
    approach runs at --max-pushes 2 with --at-max-pushes approach)."""
    import dataclasses

    from motion.feasibility import FeasibilityGate

    def clearance(self: Any, results: Any) -> float | None:  # only a revision's left push is poor
        left = any(r.primitive == "push" and r.side == "left" for r in results)
        return 0.0 if left and self.config.tried_pushes else None

    monkeypatch.setattr(FeasibilityGate, "_clearance", clearance)
    gate = dataclasses.replace(arms.gate, config=dataclasses.replace(arms.gate.config, push_direction="ranked"))
    sim = scene_from_canopy(hand_scene("leaf"), 160, 90, arms="robot", robot=arms.mjcf)
    try:
        plan = _plan(sim)
        out = execute_plan(sim, plan, gate=gate, loop=LoopConfig(
            "closed", 2, ClingoReviser(revision_verifier((), (), 2), _facts(sim), plan), at_max_pushes="approach"))
    finally:
        sim.close()
    rev = out.loop["revisions"]
    assert rev and rev[0]["verdict"] == "accepted" and rev[0]["pusher_switched"] is True, out.to_json()
    assert [p["side"] for p in out.pushes] == ["left", "right"]
    assert [(a.primitive, a.side) for a in out.actions][-1] == ("approach", "left")


def test_at_max_pushes_approach_also_approaches_when_no_revision_is_feasible(
        arms: Arms, monkeypatch: pytest.MonkeyPatch) -> None:
    """--at-max-pushes approach: the hand scene's push leaves the rays blocked, clingo accepts the
    revision, and the motion gate finds no pose for it (its IK made to fail); the primary arm runs the
    approach screened before the push, and the record says why. Under ``stop`` the same trial ends
    before the approach with the gate's reason."""
    import agrilogic.sim.push_loop as push_loop
    from motion.errors import IKFailure

    def no_pose(*args: Any, **kwargs: Any) -> Any:
        raise IKFailure("unreachable", 0.05, 0.0)

    monkeypatch.setattr(push_loop, "screen_from", no_pose)

    def make(at_max: str) -> Any:
        def loop(sim: Any, plan: Plan) -> LoopConfig:
            return LoopConfig("closed", 3, ClingoReviser(revision_verifier((), (), 3), _facts(sim), plan),
                              at_max_pushes=at_max)
        return loop

    out = _run(arms, _plan, make("approach"))
    assert [a.primitive for a in out.actions] == ["push", "approach"], out.to_json()
    assert out.loop["end"] == "revision_infeasible" and out.loop["approached_uncleared"] is True
    rev = out.loop["revisions"]
    assert len(rev) == 1 and rev[0]["verified"] and rev[0]["verdict"] == "infeasible"
    assert "unreachable" in str(rev[0]["reason"]) and not out.loop_reasons and out.access is not None
    stop = _run(arms, _plan, make("stop"))
    assert [a.primitive for a in stop.actions] == ["push"] and not stop.success
    assert stop.loop["end"] == "revision_infeasible" and "approached_uncleared" not in stop.loop
    assert any("infeasible for the motion gate" in r for r in stop.loop_reasons)


def test_at_max_pushes_withdraw_retraces_the_pushing_arm_before_the_approach(arms: Arms) -> None:
    """--at-max-pushes withdraw: the hand scene's push leaves the rays blocked; at --max-pushes 1 the
    pushing (left) arm retraces its leg and segment back to the joints it started from, then the right
    arm approaches; under ``approach`` the left arm still holds at the push's end."""
    seen: dict[str, Any] = {}

    def make(at_max: str) -> Any:
        def loop(sim: Any, plan: Plan) -> LoopConfig:
            return LoopConfig("closed", 1, ClingoReviser(revision_verifier((), (), 1), _facts(sim), plan),
                              at_max_pushes=at_max)
        return loop

    def hook(ex: Any) -> None:
        seen.update(ex=ex, q0={s: ex.q(s).copy() for s in ("left", "right")})

    out = _run(arms, _plan, make("withdraw"), hook=hook)
    assert [(a.primitive, a.side) for a in out.actions] == [("push", "left"), ("approach", "right")], out.to_json()
    assert out.loop["withdrawn"] == ["left"] and out.loop["approached_uncleared"] is True
    assert np.allclose(seen["ex"].q("left"), seen["q0"]["left"], atol=0.02)  # back where it started
    held = _run(arms, _plan, make("approach"), hook=hook)
    assert "withdrawn" not in held.loop
    assert not np.allclose(seen["ex"].q("left"), seen["q0"]["left"], atol=0.02)  # still holding
    assert out.loop["extra_time_s"] > held.loop["extra_time_s"]



def test_a_push_on_a_false_detection_runs_and_meets_no_leaf(arms: Arms) -> None:
    """A plan from pixels may push a leaf the model saw where none is (its object has no ``sim_part``,
    agrilogic/sim/perceived.py). The push runs where the gate screened it and the record says it
    touched nothing; before, the loop read the missing part as ``int(None)`` and the campaign died."""
    from agrilogic.sim.executable import look_scene
    from agrilogic.sim.push_loop import object_part

    sim = build_scene(5, "ripe_leaf_occluded", 320, 180, arms="robot", robot=arms.mjcf)
    try:
        plan = _labelled(sim)
        pushed = plan.actions[0].object_id
        graph = {**sim.graph, "objects": [{**o, "sim_part": None} if o["id"] == pushed else o
                                          for o in sim.graph["objects"]]}
        seen = look_scene(graph)
        assert object_part(seen, pushed) is None and object_part(seen, 10_000) is None
        assert object_part(look_scene(sim.graph), pushed) is not None
        out = execute_plan(sim, plan, gate=arms.gate, scene=seen)
    finally:
        sim.close()
    assert not out.aborted and len(out.pushes) == 1, out.to_json()
    p = out.pushes[0]
    assert p["contact_occluder"] is False and p["contact_occluder_steps"] == 0
    assert p["occluder_displacement_m"] is None and p["tool_front_of_occluder_m"] is None
