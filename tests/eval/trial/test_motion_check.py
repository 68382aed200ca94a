"""agrilogic.eval.trial.motion_check: a trial's plans screened by the robot's motion gate."""

from __future__ import annotations

import os
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.records.log import record_from_json, record_validator  # noqa: E402
from agrilogic.eval.trial.run import run_trial  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig, TrialSpec  # noqa: E402

SMALL = {"width": 160, "height": 90}
PROXY_GT = TrialConfig(perception="gt", arms="proxy", **SMALL)


def spec(scenario: str, index: int = 0, seed: int = 7) -> TrialSpec:
    return TrialSpec(index, f"t{index:04d}", seed, scenario)


HAS_MOTION = all(__import__("importlib").util.find_spec(m) for m in ("pinocchio", "ompl"))


@pytest.mark.skipif(not HAS_MOTION, reason="the robot arms need the motion extra (pinocchio, ompl)")
def test_robot_arms_are_screened_by_the_motion_gate() -> None:
    cfg = TrialConfig(perception="gt", arms="robot", **SMALL)
    (r,) = run_trial(spec("ripe_free", seed=2), cfg, [PlannerSpec("rules")])
    record_validator()(r)
    fz = r["feasibility"]
    assert fz["checked"] and fz["screener"] == "robot"
    assert all(s["ik_ok"] is not None for s in fz["steps"])
    ex = r["execution"]
    if fz["feasible"]:
        assert ex["executed"] and ex.get("mode") == "robot"
    else:
        assert ex["abort_reason"] == "infeasible" and not r["flags"]["fne"]
    assert r["config"]["robot"].startswith("agrilogic_dual_arm_embedded")
    record_from_json(r)



# --- the typed screening (no JSON round trip, no text parsed back) ------------------------------
def _proxy_scene() -> Any:
    from agrilogic.scene import Scene, SceneObject

    def obj(oid: int, centre: list[float]) -> SceneObject:
        return SceneObject(oid, "leaf", (0.0, 0.0, 1.0, 1.0), extras={"center_3d": centre})

    return Scene("s", (obj(1, [0.5, -0.2, 0.2]), obj(3, [3.0, 0.0, 0.0])), (),
                 extras={"camera": {"T_base_camera": [[1, 0, 0, 0.1], [0, 1, 0, 0], [0, 0, 1, 1], [0, 0, 0, 1]]}})


def test_the_proxys_violations_come_from_typed_reasons() -> None:
    from agrilogic.eval.trial.motion_check import Screening
    from agrilogic.plan import Action, Plan

    screening = Screening(None, _proxy_scene())
    plan = Plan("harvest", 1, False, (Action("approach", "primary", 1), Action("approach", "primary", 3),
                                      Action("approach", "primary", 9)))
    found = screening.violations(plan)
    assert [(v.code, v.step) for v in found] == [("out_of_reach", 2), ("not_executable", 3)]
    assert found[0].message == "action 1: object 3 is out of the primary arm's reach"
    assert [s["feasible"] for s in screening.steps(plan)] == [True, False, False]


def test_the_memo_is_keyed_by_the_plans_value(monkeypatch: pytest.MonkeyPatch) -> None:
    from agrilogic.eval.trial import motion_check
    from agrilogic.plan import Action, Plan

    calls: list[Plan] = []
    real = motion_check.executable_reasons

    def counted(plan: Plan, *args: Any, **kwargs: Any) -> Any:
        calls.append(plan)
        return real(plan, *args, **kwargs)

    monkeypatch.setattr(motion_check, "executable_reasons", counted)
    screening = motion_check.Screening(None, _proxy_scene())

    def plan() -> Plan:
        return Plan("harvest", 1, False, (Action("approach", "primary", 1),))

    screening.violations(plan())
    screening.callback(plan(), screening.scene)  # an equal value: no second screening
    assert len(calls) == 1 and screening.calls == 1
