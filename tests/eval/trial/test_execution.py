"""The ``execution`` block's constructors: a plan that did not run (:func:`not_executed`) in the five
keys every record has, in the order the records keep, schema-valid; an idle plan runs nothing."""

from __future__ import annotations

import json

import pytest

from agrilogic.eval.records.lines import trial_schema
from agrilogic.eval.trial.execution import executed, not_executed
from agrilogic.eval.trial.resources import Modules
from agrilogic.plan import Plan
from agrilogic.sim.outcome import ExecConfig

KEYS = ["executed", "success", "abort_reason", "exec_time_s", "effect", "safety_events"]


def _schema_valid(block: object) -> None:
    import fastjsonschema

    fastjsonschema.compile(trial_schema()["properties"]["execution"])(block)


@pytest.mark.parametrize("reason", ["invalid_plan", "infeasible", None])
def test_not_executed_has_the_five_keys_in_the_records_order(reason: str | None) -> None:
    block = not_executed(reason)  # type: ignore[arg-type]
    assert list(block) == KEYS
    assert block["abort_reason"] == reason and block["executed"] is False and block["effect"] is None
    _schema_valid(block)


def test_a_skipped_plan_says_so_last_and_a_withheld_one_its_effect() -> None:
    skipped = not_executed(skipped=True)
    assert list(skipped) == [*KEYS, "skipped"] and skipped["skipped"] is True
    withheld = not_executed(effect="re-observe: the decision rests on uncertain FACTs rel(1,occluded,2)")
    assert list(withheld) == KEYS and withheld["effect"].startswith("re-observe")  # type: ignore[union-attr]
    _schema_valid(skipped)
    _schema_valid(withheld)


def test_the_five_dict_literals_of_run_py_are_one_constructor() -> None:
    # the blocks run.py wrote inline before, byte for byte
    before = {"executed": False, "success": False, "abort_reason": "infeasible", "exec_time_s": None,
              "effect": None, "safety_events": []}
    assert json.dumps(not_executed("infeasible")) == json.dumps(before)
    before_skip = {"executed": False, "success": False, "abort_reason": None, "exec_time_s": None,
                   "effect": None, "safety_events": [], "skipped": True}
    assert json.dumps(not_executed(skipped=True)) == json.dumps(before_skip)


def test_an_idle_plan_runs_nothing_and_succeeds() -> None:
    idle = Plan("idle", None, False, ())
    block = executed(None, idle, None, None, ExecConfig(), set(), Modules())  # type: ignore[arg-type]
    assert block["executed"] is True and block["success"] is True and block["exec_time_s"] == 0.0
    assert block["effect"] == "idle: nothing to execute" and block["outcome"] == "success_safe"
    _schema_valid(block)
