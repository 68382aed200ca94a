"""Execution values: the outcome's JSON rounds its numbers and lists its actions and events."""

from __future__ import annotations

import json

from agrilogic.sim.access import AccessCheck
from agrilogic.sim.outcome import ActionResult, ExecConfig, Outcome, SafetyEvent, failure_reasons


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


def _ran(outcome: str, before: float, after: float, actions: tuple[ActionResult, ...], rule: str = "access",
         access: AccessCheck | None = None) -> Outcome:
    return Outcome(outcome, outcome.startswith("success"), False, False, (), actions, (), 9.47, before, after,
                   mode="robot", success_rule=rule, access=access)


PUSH = ActionResult(0, "push", "secondary", 43, (0.5, 0.0, 1.0), True, 0.004, 4.0)
APPROACH = ActionResult(1, "approach", "primary", 42, (0.5, 0.1, 1.0), True, 0.003, 9.0)


def test_a_failed_push_says_by_how_much_it_fell_short() -> None:
    reasons = failure_reasons(_ran("failure", 0.69, 0.68, (PUSH, APPROACH)), ExecConfig())
    assert reasons == ("the push moved the target's visible fraction 0.69 -> 0.68, short of the required +0.10",)
    assert failure_reasons(_ran("failure", 0.69, 0.75, (PUSH, APPROACH)), ExecConfig(push_gain_min=0.05)) == (
        "no success criterion failed that the outcome records",)


def test_blocked_access_rays_and_a_missed_goal_are_counted() -> None:
    missed = ActionResult(1, "approach", "primary", 42, (0.5, 0.1, 1.0), False, 0.0346, 9.0)
    blocked = AccessCheck(rays=9, leaf_blocked=3, rigid_blocked=1)
    reasons = failure_reasons(_ran("failure", 0.5, 0.5, (missed,), access=blocked), ExecConfig())
    assert reasons == ("approach(primary, 42) ended 0.035 m from its goal (tolerance 0.020 m)",
                       "access blocked: 3 of 9 rays from the gripper to the target hit a leaf first (success needs 0)")


def test_the_old_visible_fraction_rule_names_its_threshold() -> None:
    out = _ran("failure", 0.40, 0.45, (PUSH, APPROACH), rule="visible_fraction")
    assert failure_reasons(out, ExecConfig()) == (
        "the push left the target's visible fraction at 0.45 (before 0.40); the visible-fraction rule needs a rise "
        "to at least 0.50",)


def test_a_success_or_an_abort_has_no_failure_reasons() -> None:
    assert failure_reasons(_ran("success_safe", 0.4, 0.9, (PUSH, APPROACH)), ExecConfig()) == ()
    abort = Outcome("abort", False, False, True, ("infeasible",), (), (), 0.0, None, None)
    assert failure_reasons(abort, ExecConfig()) == ()
