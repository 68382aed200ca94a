"""The closed loop's looks before and after an approach (agrilogic/sim/loop_aim.py, ``--aim access``) in
MuJoCo: the hand scene's leaf stays on the camera-facing approach's rays after its push."""

from __future__ import annotations

from typing import Any

import pytest
from hand_canopy import hand_scene  # registered by tests/conftest.py

from agrilogic.eval.trial.spec import GT_K_REL
from agrilogic.facts import build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.plan import Action, Plan
from agrilogic.scene import scene_from_json
from agrilogic.sim.bundle import scene_from_canopy
from agrilogic.sim.execute import execute_plan
from agrilogic.sim.push_loop import LoopConfig
from agrilogic.sim.revise import ClingoReviser, revision_verifier

pytest.importorskip("pinocchio")
pytest.importorskip("ompl")

from agrilogic.sim.robot_plan import Arms, load_arms  # noqa: E402


@pytest.fixture(scope="module")
def arms() -> Arms:
    return load_arms(None, seed=0)


def _ids(sim: Any) -> dict[int, int]:
    return {int(o["sim_part"]): int(o["id"]) for o in sim.graph["objects"]}


def _plan(sim: Any) -> Plan:
    ids = _ids(sim)
    return Plan("harvest", ids[3], True, (Action("push", "secondary", ids[4]), Action("approach", "primary", ids[3])))


def _facts(sim: Any) -> Any:
    return build_facts(scene_from_json(sim.graph, str(sim.graph["scene_id"])), AdmissionConfig(k_rel=GT_K_REL))


def _run(arms: Arms, plan_of: Any, loop: Any) -> Any:
    sim = scene_from_canopy(hand_scene("leaf"), 160, 90, arms="robot", robot=arms.mjcf)
    try:
        plan = plan_of(sim)
        return execute_plan(sim, plan, gate=arms.gate, loop=loop(sim, plan))
    finally:
        sim.close()


def _aimed(at_max: str, aim: str, max_pushes: int = 1) -> Any:
    def loop(sim: Any, plan: Plan) -> LoopConfig:
        return LoopConfig("closed", max_pushes, ClingoReviser(revision_verifier((), (), max_pushes), _facts(sim), plan),
                          at_max_pushes=at_max, aim=aim)
    return loop


def test_aim_access_backs_out_and_approaches_again_after_the_uncleared_approach(arms: Arms) -> None:
    """--aim access: the hand scene's push leaves a leaf on the rays; at --max-pushes 1 the pushing arm
    withdraws and the screened, camera-facing approach runs; its gripper meets the leaf, so the loop
    looks again, casts the access rays from every orientation the gate can screen, backs the arm out
    and approaches with the first feasible one through fewer leaf-blocked rays; the record says which.
    Without the aim the trial ends with the camera-facing approach."""
    out = _run(arms, _plan, _aimed("withdraw", "access"))
    aims = out.loop["aims"]
    assert out.loop["aim"] == "access" and len(aims) >= 1, out.to_json()
    first = aims[0]
    assert first["at"] == "after_approach" and first["before"] == "camera" and first["blocked_before"] > 0
    blocked = {b[0]: b[1] for b in first["blocked"]}
    rigid = {b[0]: b[2] for b in first["blocked"]}
    assert set(blocked) >= {"camera", "tilt15_below", "tilt30_left"}
    assert first["screened"] == sorted(first["screened"], key=lambda n: (blocked[n], rigid[n], list(blocked).index(n)))
    assert all(blocked[n] < first["blocked_before"] for n in first["screened"])
    approach = out.actions[-1]
    kept = [a for a in aims if a["chosen"]]
    assert kept and approach.primitive == "approach" and approach.orientation == kept[-1]["chosen"] != "camera"
    assert approach.side == kept[-1]["side"] and out.access is not None
    assert out.loop["observations"] == 1 + len(aims)  # the look after the push, then one per aim
    plain = _run(arms, _plan, _aimed("withdraw", "none"))
    assert "aims" not in plain.loop and plain.actions[-1].orientation == "camera"
    assert plain.access is not None and plain.access.leaf_blocked == first["blocked_before"]
    assert out.access.leaf_blocked < plain.access.leaf_blocked
    assert out.loop["extra_time_s"] > plain.loop["extra_time_s"]  # the back-out and the new approach


def test_an_approach_that_arrives_clear_is_not_aimed(arms: Arms) -> None:
    """The look after an approach acts only where the gripper met a leaf: the seeded scene's push clears
    the target, the approach arrives clear, and no aim is recorded."""
    from agrilogic.sim.bundle import build_scene

    sim = build_scene(5, "ripe_leaf_occluded", 320, 180, arms="robot", robot=arms.mjcf)
    try:
        lab = sim.labels
        plan = Plan("harvest", lab["target_id"], True, (Action("push", "secondary", lab["flexible_occluders"][0]),
                                                        Action("approach", "primary", lab["target_id"])))
        out = execute_plan(sim, plan, gate=arms.gate, loop=_aimed("withdraw", "access", 3)(sim, plan))
    finally:
        sim.close()
    assert out.access is not None and out.access.clear, out.to_json()
    assert out.loop["aim"] == "access" and out.loop["aims"] == []
