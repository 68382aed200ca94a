"""agrilogic/planners/solved.py: reading plans back from answer sets, decision keys, and the
integrity constraint that removes exactly one decision from the plan space."""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

import clingo
import pytest
import solver_oracle as so  # registered by tests/conftest.py
from hypothesis import given
from hypothesis import strategies as st

from agrilogic.facts import FactSet
from agrilogic.ontology import Ontology
from agrilogic.plan import Plan
from agrilogic.planners.solved import decision_key, exclusion_constraint, plan_from_symbols
from agrilogic.solver.ruleset import RuleSet
from agrilogic.solver.vocabulary import vocabulary_program

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_PUSH = clingo.Function("default_push_mm", [clingo.Number(80)])


def _sorted_evidence(plan: dict[str, Any]) -> dict[str, Any]:
    ev = plan["evidence"]
    return {**plan, "evidence": {"attributes": sorted(ev["attributes"]), "relations": sorted(ev["relations"])}}


# ---------------------------------------------------------------------------
# plan_from_symbols
# ---------------------------------------------------------------------------
@so.SETTINGS
@given(st.data())
def test_plan_from_symbols_reads_back_the_candidate_atoms(data: st.DataObject) -> None:
    w = so.World.of(so.facts_of(data.draw(so.scenes())))
    plan = so.near_plan(data.draw, w)
    symbols = [*Plan.from_json(plan).candidate_atoms(), DEFAULT_PUSH]
    random.Random(data.draw(st.integers(0, 1000))).shuffle(symbols)
    back = plan_from_symbols(symbols).to_json()
    expected = so.with_displacements(_sorted_evidence(plan))
    assert back == expected


def test_plan_from_symbols_of_an_empty_model_is_idle() -> None:
    assert plan_from_symbols([]).to_json() == {"task": "idle", "target_id": None, "cooperation": False, "actions": [],
                                     "evidence": {"attributes": [], "relations": []}}


def test_plan_from_symbols_without_default_push_leaves_displacement_out() -> None:
    fn, num = clingo.Function, clingo.Number
    symbols = [fn("cand_task", [fn("harvest")]), fn("cand_target", [num(1)]), fn("cand_coop", [num(1)]),
               fn("cand_action", [num(2), fn("approach"), fn("primary"), num(1)]),
               fn("cand_action", [num(1), fn("push"), fn("secondary"), num(2)])]
    plan = plan_from_symbols(symbols).to_json()
    assert plan["actions"] == [{"primitive": "push", "arm": "secondary", "object_id": 2},
                               {"primitive": "approach", "arm": "primary", "object_id": 1}]
    assert plan["cooperation"] is True
    with_disp = plan_from_symbols([*symbols, fn("cand_displacement", [num(1), num(150)])]).to_json()
    assert with_disp["actions"][0]["displacement"] == pytest.approx(0.15)


def test_plan_from_symbols_ignores_other_atoms() -> None:
    fn, num = clingo.Function, clingo.Number
    plan = plan_from_symbols([fn("cand_task", [fn("prune")]), fn("cand_target", [num(4)]),
                              fn("warranted", [fn("prune")]), fn("preference", [num(60), clingo.String("x")]),
                              fn("cand_coop", [num(0)])]).to_json()
    assert (plan["task"], plan["target_id"], plan["cooperation"], plan["actions"]) == ("prune", 4, False, [])


# ---------------------------------------------------------------------------
# decision_key
# ---------------------------------------------------------------------------
def test_decision_key_ignores_evidence_and_displacement() -> None:
    a = so.make_plan("harvest", 1, True, [so.act("push", "secondary", 2, 0.08), so.act("approach", "primary", 1)],
                     [[1, "ripe"]], [[1, "occluded", 2]])
    b = so.make_plan("harvest", 1, True, [so.act("push", "secondary", 2, 0.15), so.act("approach", "primary", 1)])
    assert decision_key(Plan.from_json(a)) == decision_key(Plan.from_json(b)) == so.key(a)


@pytest.mark.parametrize("edit", ["task", "target", "coop", "order", "arm", "object", "extra"])
def test_decision_key_tells_decisions_apart(edit: str) -> None:
    base = so.make_plan("harvest", 1, True, [so.act("push", "secondary", 2), so.act("push", "secondary", 3),
                                              so.act("approach", "primary", 1)])
    other = so.make_plan(base["task"], base["target_id"], base["cooperation"], base["actions"])
    acts = other["actions"]
    if edit == "task":
        other["task"] = "thin"
    elif edit == "target":
        other["target_id"] = None
    elif edit == "coop":
        other["cooperation"] = False
    elif edit == "order":
        acts[0], acts[1] = acts[1], acts[0]
    elif edit == "arm":
        acts[0]["arm"] = "primary"
    elif edit == "object":
        acts[0]["object_id"] = 4
    else:
        acts.append(so.act("approach", "primary", 1))
    assert decision_key(Plan.from_json(base)) != decision_key(Plan.from_json(other))


# ---------------------------------------------------------------------------
# exclusion_constraint: removes exactly one decision
# ---------------------------------------------------------------------------
def _excluded(rules: RuleSet, facts: FactSet, constraint: str, plan: dict[str, Any]) -> bool:
    """Does the constraint reject this plan? (the verifier's program, the plan as facts)"""
    text = "".join(f"{a}.\n" for a in Plan.from_json(plan).candidate_atoms())
    text += "cand_no_target :- not cand_target(_).\n" + constraint
    g = rules.control("verify", facts.statements + vocabulary_program(Ontology.load()), text)
    g.ground([("base", [])])
    return not g.models(limit=1)


def test_exclusion_constraint_text() -> None:
    plan = so.make_plan("harvest", 3, True, [so.act("push", "secondary", 4, 0.08), so.act("approach", "primary", 3)])
    assert exclusion_constraint(Plan.from_json(plan)) == (
        ":- cand_task(harvest), cand_coop(1), cand_target(3), cand_action(1,push,secondary,4), "
        "cand_action(2,approach,primary,3), not action_at(3).\n")
    idle = so.make_plan("idle", None, False, [])
    assert exclusion_constraint(Plan.from_json(idle)) == (
        ":- cand_task(idle), cand_coop(0), cand_no_target, not action_at(1).\n")


@so.SETTINGS
@given(st.data())
def test_exclusion_constraint_rejects_exactly_its_decision(rules: RuleSet, data: st.DataObject) -> None:
    facts = so.facts_of(data.draw(so.scenes()))
    w = so.World.of(facts)
    decisions = so.decisions(w)
    chosen = data.draw(st.sampled_from(decisions))
    constraint = exclusion_constraint(Plan.from_json(chosen))
    # the same decision with other evidence is still excluded
    assert _excluded(rules, facts, constraint, so.with_support(w, chosen))
    other = so.near_plan(data.draw, w)
    assert _excluded(rules, facts, constraint, other) == (so.key(other) == so.key(chosen))
    # a longer sequence with the same prefix is another decision
    longer = {**chosen, "actions": [*chosen["actions"], so.act("approach", "primary", w.ids[0])]}
    assert not _excluded(rules, facts, constraint, longer)
