"""agrilogic.eval.trial.motion_check: a trial's plans screened by the robot's motion gate."""

from __future__ import annotations

import os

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

