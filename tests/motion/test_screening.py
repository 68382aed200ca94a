"""Violation construction helpers of the per-action screening."""

from __future__ import annotations

from motion.screening import ActionResult, violation, who


def test_violation_has_the_feasibility_shape() -> None:
    v = violation("no_path", "step 2 (approach, primary arm = right): blocked", 2, (1, 3),
                  "motion/planning.py:plan_joint_path", "timeout", obstacle_id=3)
    assert (v.category, v.severity, v.code, v.step, v.objects) == (
        "feasibility", "error", "no_path", 2, (1, 3))
    doc = v.to_json()
    assert doc["rule"] == "motion/planning.py:plan_joint_path" and doc["obstacle_id"] == 3
    assert doc["detail"] == "timeout"


def test_who_names_step_primitive_and_arm() -> None:
    assert who(1, "push", "secondary", "left") == "step 1 (push, secondary arm = left)"


def test_action_result_feasible_follows_its_errors() -> None:
    ok = ActionResult(1, "approach", "primary", "right", 1)
    bad = ActionResult(1, "approach", "primary", "right", 1,
                       violations=(violation("x", "m", 1, (), "r"),))
    assert ok.feasible and not bad.feasible
