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


def test_aim_access_turns_the_uncleared_approach_to_the_orientation_that_sees_the_target(arms: Arms) -> None:
    """--aim access: the hand scene's push leaves a leaf on the camera-facing approach's rays; at
    --max-pushes 1 the loop looks again, casts the access rays from every orientation the gate can
    screen, and the approach runs with the first feasible one that sees the target through fewer
    blocked rays; the record says which. Without the aim the approach keeps the camera-facing tool."""
    out = _run(arms, _plan, _aimed("withdraw", "access"))
    aims = out.loop["aims"]
    assert out.loop["aim"] == "access" and len(aims) >= 1, out.to_json()
    first = aims[0]
    assert first["at"] == "max_pushes" and first["before"] == "camera" and first["blocked_before"] > 0
    blocked = {b[0]: b[1] for b in first["blocked"]}
    rigid = {b[0]: b[2] for b in first["blocked"]}
    assert set(blocked) >= {"camera", "tilt15_below", "tilt30_left"} and blocked["camera"] == first["blocked_before"]
    assert first["screened"] == sorted(first["screened"], key=lambda n: (blocked[n], rigid[n], list(blocked).index(n)))
    assert all(blocked[n] < first["blocked_before"] for n in first["screened"])
    approach = out.actions[-1]
    assert approach.primitive == "approach" and approach.orientation == first["chosen"] != "camera"
    assert approach.side == first["side"] and out.access is not None
    plain = _run(arms, _plan, _aimed("withdraw", "none"))
    assert "aims" not in plain.loop and plain.actions[-1].orientation == "camera"
    assert out.access.leaf_blocked < (plain.access.leaf_blocked if plain.access else 0) or out.access.clear


def test_aim_access_looks_before_an_approach_the_plan_makes_without_a_push(arms: Arms) -> None:
    """A plan that approaches the hidden fruit without pushing: under --aim access the closed loop
    casts the rays from the screened pose before the arm moves, and aims the approach ("no_push")."""
    def alone(sim: Any) -> Plan:
        return Plan("harvest", _ids(sim)[3], False, (Action("approach", "primary", _ids(sim)[3]),))

    out = _run(arms, alone, _aimed("stop", "access"))
    aims = out.loop["aims"]
    assert aims and aims[0]["at"] == "no_push" and aims[0]["blocked_before"] > 0, out.to_json()
    assert [a.primitive for a in out.actions] == ["approach"] and out.actions[0].orientation == aims[0]["chosen"]
    assert out.loop["observations"] == 0  # nothing was pushed: the first frame is the look


def test_aim_access_backs_out_and_approaches_again_when_the_arrival_meets_a_leaf(
        arms: Arms, monkeypatch: pytest.MonkeyPatch) -> None:
    """The look after an approach: with the look before it switched off, the camera-facing approach
    arrives with a leaf on its rays; the arm backs out along its path, the scene is rendered again
    and the approach runs again with a better orientation ("after_approach"), at most 3 in all."""
    import agrilogic.sim.push_loop as push_loop

    real = push_loop.aims_here
    monkeypatch.setattr(push_loop, "aims_here", lambda *a, after=False: after and real(*a, after=True))

    def alone(sim: Any) -> Plan:
        return Plan("harvest", _ids(sim)[3], False, (Action("approach", "primary", _ids(sim)[3]),))

    out = _run(arms, alone, _aimed("stop", "access"))
    aims = out.loop["aims"]
    assert aims and all(a["at"] == "after_approach" for a in aims) and len(aims) <= 2, out.to_json()
    assert aims[0]["before"] == "camera" and out.loop["observations"] == len(aims)
    kept = [a["chosen"] for a in aims if a["chosen"]]
    assert kept and out.actions[-1].orientation == kept[-1] and out.loop["extra_time_s"] > 0
