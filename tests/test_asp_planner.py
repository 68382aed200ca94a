"""--planner asp: every plan is valid, the planner is complete and optimal against a brute-force
search of small scenes, --alternatives, the feasibility re-plan loop and ``enumerate``.

The brute force and the preference vector are re-implemented in tests/solver_oracle.py (plain
Python, no clingo); every plan the brute force calls valid is also checked with the Verifier.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import solver_oracle as so  # registered by tests/conftest.py
from hypothesis import given
from hypothesis import strategies as st

from agrilogic.facts import FactSet
from agrilogic.plan import Plan
from agrilogic.planners.asp import AspPlanner, PlanSpace
from agrilogic.planners.base import SolvedPlan
from agrilogic.planners.solved import decision_key
from agrilogic.scene import Scene
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier
from agrilogic.violation import Violation

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted(p for p in (ROOT / "examples").glob("*.json") if not p.name.endswith(".plan.json"))


@pytest.fixture(scope="module")
def asp(rules: RuleSet, verifier: Verifier) -> AspPlanner:
    return AspPlanner(rules, verifier)


def _facts(path: Path) -> FactSet:
    return so.facts_of(so.load_json(path))


def _assert_optimal_valid_plan(verifier: Verifier, facts: FactSet, result: Any) -> None:
    """The planner's plan is valid (Verifier and oracle), in the planner's space, and optimal."""
    w = so.World.of(facts)
    space = so.planner_space(w)
    assert space, "the brute force finds a valid plan for a warranted task (or idle)"
    assert result.plan_json is not None, f"the asp planner found no plan: {result.to_json().get('failure')}"
    check = verifier.check(facts, result.plan_json)
    assert check.valid, [v.code for v in check.errors]
    assert result.verification is not None and result.verification.valid
    assert result.accepted
    assert so.valid(w, result.plan_json)
    assert so.key(result.plan_json) in {so.key(p) for p in space}
    task = result.plan_json["task"]
    assert (task in so.warranted(w)) if task != "idle" else not so.warranted(w)
    # the plan cites exactly the FACTs its decision rests on
    assert result.plan_json["evidence"] == so.with_support(w, result.plan_json)["evidence"]
    best = min(so.planner_cost(w, p) for p in space)
    assert tuple(result.to_json()["cost"]) == so.planner_cost(w, result.plan_json) == best


# ---------------------------------------------------------------------------
# The brute force itself (the base of every comparison below)
# ---------------------------------------------------------------------------
def test_bruteforce_pruning_loses_no_valid_plan() -> None:
    """The pruned depth-first search finds exactly what the unpruned product finds."""
    raw = {"scene_id": "t", "objects": [
        {"id": 1, "class": "fruit", "bbox": [0, 0, 10, 10], "attributes": ["red"]},
        {"id": 2, "class": "leaf", "bbox": [0, 0, 10, 10]},
        {"id": 3, "class": "leaf", "bbox": [0, 0, 10, 10]}],
        "relations": [{"subject": 1, "predicate": "occluded", "object": 2},
                      {"subject": 1, "predicate": "occluded", "object": 3},
                      {"subject": 2, "predicate": "occluded", "object": 3}]}
    w = so.World.of(so.facts_of(raw))
    pruned = so.decisions(w, 3)
    full = so.decisions_exhaustive(w, 3)
    assert [so.key(p) for p in pruned] == [so.key(p) for p in full]
    # harvest 1 with 0, 1 or 2 ordered pushes; prune 2 with 0 or 1 push; prune 3; idle
    assert len(pruned) == 5 + 2 + 1 + 1


@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_every_bruteforce_valid_plan_passes_the_verifier(verifier: Verifier, path: Path) -> None:
    facts = _facts(path)
    w = so.World.of(facts)
    found = so.decisions(w)
    assert found
    for p in found:
        assert verifier.check(facts, p).valid, p
        assert verifier.check(facts, so.with_support(w, p)).valid, p


@so.SETTINGS
@given(st.data())
def test_oracle_agrees_with_the_verifier_on_random_plans(verifier: Verifier, data: st.DataObject) -> None:
    facts = so.facts_of(data.draw(so.scenes()))
    w = so.World.of(facts)
    plan = so.near_plan(data.draw, w)
    got = verifier.check(facts, plan)
    assert {v.code for v in got.errors} == so.errors(w, plan)
    assert got.valid == so.valid(w, plan)


# ---------------------------------------------------------------------------
# Every asp plan is valid, and optimal
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("path", SCENES, ids=lambda p: p.stem)
def test_asp_plan_on_every_example_is_valid_and_optimal(asp: AspPlanner, verifier: Verifier, path: Path) -> None:
    facts = _facts(path)
    result = asp.plan(facts)
    assert result.planner == "asp"
    _assert_optimal_valid_plan(verifier, facts, result)


def test_asp_plans_of_known_scenes(asp: AspPlanner) -> None:
    expect = {"harvest_rigid_stem": ("harvest", 3), "idle_nothing": ("idle", None),
              "prune_foliage": ("prune", 2), "fig4_leaf_occlusion": ("harvest", 1),
              # the smallest box of the largest dense cluster, as Algorithm 1 and the rule
              # sheet choose (planner.lp @43; before issue #14 the planner took fruit 1)
              "thin_cluster": ("thin", 3)}
    for stem, (task, target) in expect.items():
        plan = asp.plan(_facts(ROOT / "examples" / f"{stem}.json")).plan_json
        assert plan is not None and (plan["task"], plan["target_id"]) == (task, target), stem
    plan = asp.plan(_facts(ROOT / "examples" / "harvest_rigid_stem.json")).plan_json
    assert plan is not None
    assert plan["cooperation"] is True
    assert [(a["primitive"], a["arm"], a["object_id"]) for a in plan["actions"]] == [
        ("push", "secondary", 4), ("approach", "primary", 3)]
    assert plan["actions"][0]["displacement"] == pytest.approx(0.08)


@so.SETTINGS
@given(st.integers(0, 2).flatmap(lambda k: so.scenes(ripe=k)))
def test_asp_planner_is_complete_sound_and_optimal_on_random_scenes(
    asp: AspPlanner, verifier: Verifier, raw: dict[str, Any]
) -> None:
    facts = so.facts_of(raw)
    for p in so.planner_space(so.World.of(facts)):  # every brute-force plan passes the Verifier too
        assert verifier.check(facts, p).valid, p
    _assert_optimal_valid_plan(verifier, facts, asp.plan(facts))


def test_no_valid_plan_is_a_failure_with_its_reason(verifier: Verifier) -> None:
    rules = RuleSet.load(consts=["max_actions=0"])  # no action fits: harvest is impossible, idle excluded
    result = AspPlanner(rules, Verifier(rules)).plan(_facts(ROOT / "examples" / "harvest_rigid_stem.json"))
    assert result.plan_json is None and result.verification is None and not result.accepted
    assert "no valid plan" in result.to_json()["failure"]["reason"]
    assert result.to_json()["replans"] == [] and result.to_json()["alternatives"] == []
    assert result.to_json()["plan"] is None


def test_preferences_name_every_cost_level(asp: AspPlanner) -> None:
    result = asp.plan(_facts(ROOT / "examples" / "harvest_rigid_stem.json"))
    prefs = result.to_json()["preferences"]
    assert [int(k) for k in prefs] == list(so.LEVELS)
    assert len(result.to_json()["cost"]) == len(prefs)
    assert "harvest before prune before thin" in prefs["60"]
    assert all(isinstance(v, str) and v for v in prefs.values())


# ---------------------------------------------------------------------------
# --alternatives N
# ---------------------------------------------------------------------------
def _check_alternatives(verifier: Verifier, facts: FactSet, result: Any, n: int) -> None:
    w = so.World.of(facts)
    space = so.planner_space(w)
    alts = result.to_json()["alternatives"]
    assert len(alts) == min(n, len(space) - 1)
    plans = [result.plan_json] + [a["plan"] for a in alts]
    costs = [tuple(result.to_json()["cost"])] + [tuple(a["cost"]) for a in alts]
    assert len({decision_key(Plan.from_json(p)) for p in plans}) == len(plans), "decisions are distinct"
    for p, c in zip(plans, costs, strict=True):
        assert verifier.check(facts, p).valid
        assert so.key(p) in {so.key(q) for q in space}
        assert c == so.planner_cost(w, p)
    assert costs == sorted(costs), "costs are non-decreasing (lexicographic, highest priority first)"
    assert costs == sorted(so.planner_cost(w, p) for p in space)[: len(costs)], "the N next-best"


def test_alternatives_on_harvest_rigid_stem(rules: RuleSet, verifier: Verifier) -> None:
    facts = _facts(ROOT / "examples" / "harvest_rigid_stem.json")
    result = AspPlanner(rules, verifier, alternatives=2).plan(facts)
    _check_alternatives(verifier, facts, result, 2)
    assert [(a["plan"]["task"], a["plan"]["target_id"]) for a in result.to_json()["alternatives"]] == [
        ("harvest", 1), ("harvest", 3)]
    assert all(set(a) == {"plan", "cost"} for a in result.to_json()["alternatives"])


def test_alternatives_stop_when_the_space_is_exhausted(rules: RuleSet, verifier: Verifier) -> None:
    facts = _facts(ROOT / "examples" / "idle_nothing.json")
    result = AspPlanner(rules, verifier, alternatives=5).plan(facts)
    assert result.plan_json is not None and result.plan_json["task"] == "idle"
    assert result.to_json()["alternatives"] == []


@so.SETTINGS
@given(st.integers(0, 2).flatmap(lambda k: so.scenes(ripe=k)))
def test_alternatives_on_random_scenes(rules: RuleSet, verifier: Verifier, raw: dict[str, Any]) -> None:
    facts = so.facts_of(raw)
    result = AspPlanner(rules, verifier, alternatives=3).plan(facts)
    _check_alternatives(verifier, facts, result, 3)


def test_alternatives_zero_reports_none(asp: AspPlanner) -> None:
    result = asp.plan(_facts(ROOT / "examples" / "harvest_rigid_stem.json"))
    assert result.to_json()["alternatives"] == []


# ---------------------------------------------------------------------------
# enumerate(facts, n)
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("n", [1, 2, 3, 10])
def test_enumerate_gives_the_n_best_distinct_valid_decisions(asp: AspPlanner, verifier: Verifier, n: int) -> None:
    facts = _facts(ROOT / "examples" / "harvest_rigid_stem.json")
    w = so.World.of(facts)
    space = so.planner_space(w)
    got = asp.enumerate(facts, n)
    assert all(isinstance(s, SolvedPlan) for s in got)
    assert len(got) == min(n, len(space))
    assert got[0].plan == asp.plan(facts).plan
    assert len({decision_key(s.plan) for s in got}) == len(got)
    assert all(verifier.check(facts, s.plan).valid for s in got)
    costs = [s.cost for s in got]
    assert costs == sorted(costs) == sorted(so.planner_cost(w, p) for p in space)[: len(got)]
    assert got[0].to_json() == {"plan": got[0].plan.to_json(), "cost": list(got[0].cost)}


def test_enumerate_with_no_valid_plan_is_empty() -> None:
    rules = RuleSet.load(consts=["max_actions=0"])
    assert AspPlanner(rules, Verifier(rules)).enumerate(_facts(ROOT / "examples" / "harvest_rigid_stem.json"), 3) == []


def test_enumerate_zero_is_empty(asp: AspPlanner) -> None:
    assert asp.enumerate(_facts(ROOT / "examples" / "harvest_rigid_stem.json"), 0) == []


def test_plan_space_excluding_every_decision_leaves_nothing(rules: RuleSet) -> None:
    facts = _facts(ROOT / "examples" / "fig4_leaf_occlusion.json")
    space = PlanSpace(rules, facts)
    seen = []
    while True:
        best, _ = space.best()
        if best is None:
            break
        seen.append(so.key(best.plan.to_json()))
        space.exclude(best.plan)
        assert len(seen) <= 20
    w = so.World.of(facts)
    assert sorted(map(repr, seen)) == sorted(repr(so.key(p)) for p in so.planner_space(w))


# ---------------------------------------------------------------------------
# Feasibility in the loop (a test double for the motion gate)
# ---------------------------------------------------------------------------
def _infeasible(step: int | None, obj: int, code: str = "unreachable") -> Violation:
    return Violation(category="feasibility", severity="error", code=code, message=f"object {obj} cannot be reached",
                     objects=(obj,), rule="test-double", step=step)


class Gate:
    """A feasibility callback that records its calls (each plan as its JSON, and the scene)."""

    def __init__(self, judge: Any) -> None:
        self.judge = judge
        self.calls: list[tuple[dict[str, Any], Scene]] = []

    def __call__(self, plan: Plan, scene: Scene) -> tuple[Violation, ...]:
        self.calls.append((plan.to_json(), scene))
        return tuple(self.judge(plan.to_json()))


def _reject_approach_on(x: int) -> Gate:
    return Gate(lambda plan: [_infeasible(k, x) for k, a in enumerate(plan["actions"], 1)
                              if a["primitive"] == "approach" and a["object_id"] == x])


def test_rejected_approach_replans_to_another_target(rules: RuleSet, verifier: Verifier) -> None:
    path = ROOT / "examples" / "harvest_rigid_stem.json"
    facts = _facts(path)
    gate = _reject_approach_on(3)
    result = AspPlanner(rules, verifier, feasibility=gate).plan(facts)
    assert result.plan_json is not None and result.accepted
    assert result.plan_json["target_id"] == 1
    assert all(a["object_id"] != 3 for a in result.plan_json["actions"])
    assert verifier.check(facts, result.plan_json).valid
    replans = result.to_json()["replans"]
    assert len(replans) == 1
    assert replans[0]["plan"]["target_id"] == 3
    assert replans[0]["violations"][0]["code"] == "unreachable"
    assert replans[0]["violations"][0]["category"] == "feasibility"
    # the gate saw each plan with the admitted scene; the accepted plan was screened too
    assert [c[0]["target_id"] for c in gate.calls] == [3, 1]
    assert {o.id for o in gate.calls[0][1].objects} == {1, 2, 3, 4}


def test_the_admitted_scene_of_the_facts_reaches_the_gate(rules: RuleSet, verifier: Verifier) -> None:
    path = ROOT / "examples" / "harvest_rigid_stem.json"
    facts = _facts(path)
    gate = Gate(lambda plan: [])
    AspPlanner(rules, verifier, feasibility=gate).plan(facts)
    assert gate.calls and gate.calls[0][1] is facts.scene


def test_rejected_push_replans_the_same_target_without_it(rules: RuleSet, verifier: Verifier) -> None:
    facts = _facts(ROOT / "examples" / "fig4_leaf_occlusion.json")
    gate = Gate(lambda plan: [_infeasible(k, a["object_id"]) for k, a in enumerate(plan["actions"], 1)
                              if a["primitive"] == "push"])
    result = AspPlanner(rules, verifier, feasibility=gate).plan(facts)
    assert result.plan_json is not None and result.accepted
    plan = result.plan_json
    assert (plan["task"], plan["target_id"], plan["cooperation"]) == ("harvest", 1, False)
    assert [a["primitive"] for a in result.plan_json["actions"]] == ["approach"]
    assert [r["plan"]["actions"][0]["object_id"] for r in result.to_json()["replans"]] == [2]


def test_rejecting_everything_proves_no_feasible_plan(rules: RuleSet, verifier: Verifier) -> None:
    facts = _facts(ROOT / "examples" / "harvest_rigid_stem.json")
    gate = Gate(lambda plan: [_infeasible(None, plan["target_id"] or 0, "collision")])
    result = AspPlanner(rules, verifier, feasibility=gate).plan(facts)
    assert result.plan_json is None and result.verification is None and not result.accepted
    assert "feasib" in result.to_json()["failure"]["reason"]
    replans = result.to_json()["replans"]
    # every target the planner may choose was tried once, and each rejected plan is listed
    w = so.World.of(facts)
    assert sorted(r["plan"]["target_id"] for r in replans) == sorted(
        {p["target_id"] for p in so.planner_space(w)})
    assert len(replans) == len(gate.calls)
    for r, (seen, _) in zip(replans, gate.calls, strict=True):
        assert r["plan"] == seen
        assert verifier.check(facts, r["plan"]).valid
        assert [v["code"] for v in r["violations"]] == ["collision"]
    assert len({decision_key(Plan.from_json(r["plan"])) for r in replans}) == len(replans)


def test_max_replans_bounds_the_loop(rules: RuleSet, verifier: Verifier) -> None:
    facts = _facts(ROOT / "examples" / "harvest_rigid_stem.json")
    gate = Gate(lambda plan: [_infeasible(None, 0)])
    result = AspPlanner(rules, verifier, feasibility=gate, max_replans=0).plan(facts)
    assert result.plan_json is None
    assert len(result.to_json()["replans"]) == 1


def test_feasible_first_plan_is_kept(asp: AspPlanner, rules: RuleSet, verifier: Verifier) -> None:
    facts = _facts(ROOT / "examples" / "harvest_rigid_stem.json")
    gate = Gate(lambda plan: [])
    result = AspPlanner(rules, verifier, feasibility=gate).plan(facts)
    assert result.plan == asp.plan(facts).plan
    assert result.to_json()["replans"] == [] and len(gate.calls) == 1


# ---------------------------------------------------------------------------
# Search bounds of generate.lp follow the severity of the checks they rest on
# ---------------------------------------------------------------------------
def _push_arguments(space: PlanSpace) -> set[int]:
    atoms = space.grounded.ctl.symbolic_atoms.by_signature("action_choice", 3)
    return {a.symbol.arguments[2].number for a in atoms if a.symbol.arguments[0].name == "push"}


def _softened(tmp_path: Path, code: str) -> RuleSet:
    """The packaged rules with check ``code`` turned from an error into a warning (--replace-rules)."""
    for name in ("precondition.lp", "fact.lp", "sequence.lp"):
        text = (ROOT / "asp" / "verify" / name).read_text()
        head = f"violation_kind({code}, "
        if head in text:
            start = text.index(head)
            end = text.index(".", text.index('"', start))
            kind = text[start:end].replace(", error,", ", warning,", 1)
            assert kind != text[start:end]
            (tmp_path / name).write_text(text[:start] + kind + text[end:])
            return RuleSet.load(replace=[f"verify/{name}={tmp_path / name}"])
    raise AssertionError(f"no check {code}")


def test_push_bound_keeps_only_occluders(rules: RuleSet) -> None:
    facts = _facts(ROOT / "examples" / "fig4_leaf_occlusion.json")
    occluders = {r.object for r in facts.relations if r.predicate == "occluded"}
    space = PlanSpace(rules, facts)
    assert occluders and _push_arguments(space) == occluders


def test_softening_push_not_occluder_lifts_the_push_bound(tmp_path: Path) -> None:
    facts = _facts(ROOT / "examples" / "fig4_leaf_occlusion.json")
    softened = _softened(tmp_path, "push_not_occluder")
    space = PlanSpace(softened, facts)
    assert _push_arguments(space) == {o.id for o in facts.objects}


def test_softening_target_wrong_class_lifts_the_target_bound(tmp_path: Path) -> None:
    facts = _facts(ROOT / "examples" / "harvest_rigid_stem.json")
    softened = _softened(tmp_path, "target_wrong_class")
    lifted, default = PlanSpace(softened, facts), PlanSpace(RuleSet.load(), facts)
    assert _targets(lifted) == {o.id for o in facts.objects}
    assert _targets(default) == {o.id for o in facts.objects if o.cls in ("fruit", "leaf")}


def _targets(space: PlanSpace) -> set[int]:
    atoms = space.grounded.ctl.symbolic_atoms.by_signature("target_choice", 1)
    return {a.symbol.arguments[0].number for a in atoms}
