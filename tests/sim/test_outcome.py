"""Execution values: the outcome's JSON rounds its numbers and lists its actions and events."""

from __future__ import annotations

import json

from agrilogic.sim.outcome import ActionResult, ExecConfig, Outcome, SafetyEvent


def test_outcome_json_is_rounded_and_serialisable() -> None:
    action = ActionResult(0, "approach", "primary", 3, (0.123456, 0.0, 1.0), True, 0.0012345, 1.23456)
    event = SafetyEvent(0.51234, "rigid_contact", "primary", 4, 2.345678, penetration_m=0.0001234)
    out = Outcome("success_with_safety_risk", True, True, False, (), (action,), (event,), 1.23456,
                  0.2, 0.8)
    raw = json.loads(json.dumps(out.to_json()))
    assert raw["time_s"] == 1.235 and raw["actions"][0]["goal_b"] == [0.1235, 0.0, 1.0]
    assert raw["actions"][0]["error_m"] == 0.0012 and raw["events"][0]["force_n"] == 2.346
    assert raw["events"][0]["penetration_m"] == 0.00012 and raw["access"] is None
    assert raw["mode"] == "kinematic_proxy" and raw["abort_code"] is None


def test_exec_config_is_a_frozen_value() -> None:
    cfg = ExecConfig()
    assert cfg.reach_tolerance_m == 0.02 and hash(cfg) == hash(ExecConfig())
