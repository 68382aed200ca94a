"""The trial's side of the closed loop (agrilogic.sim.revise.py): revisions as plans
that clingo verifies with the rules in asp/ (a leaf may be pushed again up to --max-pushes)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from agrilogic.facts import build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.plan import Plan
from agrilogic.scene import scene_from_json
from agrilogic.sim.push_loop import revision_json
from agrilogic.sim.revise import ClingoReviser, loop_config, revision_verifier
from agrilogic.verify import Verifier

FIG4 = Path(__file__).resolve().parents[2] / "examples" / "fig4_leaf_occlusion.json"
PLAN = {"task": "harvest", "target_id": 1, "cooperation": True,
        "actions": [{"primitive": "push", "arm": "secondary", "object_id": 2},
                    {"primitive": "approach", "arm": "primary", "object_id": 1}]}
TYPED = Plan.from_json(PLAN)
PUSH = TYPED.actions[0]


@pytest.fixture(scope="module")
def facts():  # type: ignore[no-untyped-def]
    raw = json.loads(FIG4.read_text())
    return build_facts(scene_from_json(raw, str(raw["scene_id"])), AdmissionConfig())


def test_a_second_push_of_one_leaf_needs_the_revision_constant(facts) -> None:  # type: ignore[no-untyped-def]
    twice = {**PLAN, "actions": [PLAN["actions"][0], *PLAN["actions"]]}
    single = Verifier().check(facts, twice)
    assert not single.valid and [v.code for v in single.violations if v.is_error] == ["repeated_push"]
    assert revision_verifier((), (), 3).check(facts, twice).valid
    four = {**PLAN, "actions": [PLAN["actions"][0]] * 3 + [PLAN["actions"][1]]}
    assert not revision_verifier((), (), 2).check(facts, four).valid  # the third push of leaf 2
    # a user's -c max_pushes_per_object is replaced by --max-pushes
    assert revision_verifier((), ("max_pushes_per_object=1",), 3).check(facts, twice).valid


def test_the_reviser_pushes_the_blocking_leaf_then_the_pushed_one(facts) -> None:  # type: ignore[no-untyped-def]
    reviser = ClingoReviser(revision_verifier((), (), 3), facts, TYPED)
    executed = [PUSH]
    assert reviser.candidates(executed, [5, 2]) == [5, 2]
    rev = reviser(executed, [], facts.scene)
    assert rev.verified and rev.plan is not None
    assert [(a.primitive, a.object_id) for a in rev.plan.actions] == [("push", 2), ("push", 2), ("approach", 1)]
    assert revision_json(rev.plan) == {"task": "harvest", "target_id": 1, "cooperation": True, "actions": [
        *PLAN["actions"][:1], *PLAN["actions"]]}  # the record's shape: no evidence key
    # a leaf pushed again keeps its push's displacement
    shallow = [dataclasses.replace(PUSH, displacement_m=0.02)]
    assert reviser(shallow, [], facts.scene).plan.actions[1].displacement_m == 0.02  # type: ignore[union-attr]
    # object 4 (a stem) blocks: clingo refuses to push it, the leaf is pushed again instead
    rev = reviser(executed, [4], facts.scene)
    assert rev.verified and rev.plan.actions[1].object_id == 2  # type: ignore[union-attr]


def test_a_revision_clingo_rejects_says_why(facts) -> None:  # type: ignore[no-untyped-def]
    reviser = ClingoReviser(Verifier(), facts, TYPED)  # the single-shot rules: each leaf once
    rev = reviser([PUSH], [4], facts.scene)
    assert not rev.verified and rev.plan is not None
    assert "push_not_flexible" in rev.violations and rev.reason


def test_loop_config_has_a_reviser_only_when_closed(facts) -> None:  # type: ignore[no-untyped-def]
    assert loop_config("single", 3, (), (), facts, TYPED).reviser is None
    closed = loop_config("closed", 2, (), (), facts, TYPED)
    assert closed.protocol == "closed" and closed.max_pushes == 2 and closed.reviser is not None
    assert closed.at_max_pushes == "stop"
    assert loop_config("closed", 2, (), (), facts, TYPED, "approach").at_max_pushes == "approach"


def test_max_pushes_bound_is_one_line() -> None:
    from agrilogic.errors import InputError
    from agrilogic.sim.revise import check_max_pushes, plan_actions_bound

    MAX_PUSHES = plan_actions_bound() - 1  # noqa: N806 (asp/domain.lp max_actions, less the approach)

    check_max_pushes(1)
    check_max_pushes(MAX_PUSHES)
    for bad in (0, MAX_PUSHES + 1):
        with pytest.raises(InputError, match=rf"--max-pushes: must be in 1..{MAX_PUSHES} .* got {bad}"):
            check_max_pushes(bad)
