"""explain --minimal and --fix (agrilogic/diagnose.py), against a brute-force search of small scenes.

Minimal cores: the core's claims hold in no valid plan, and dropping any one of them gives a set
that some valid plan makes (both by brute force, tests/solver_oracle.py). Nearest fixes: valid,
and no farther from the candidate than any valid plan under asp/fix.lp's documented weights,
measured with an independent distance function.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
import solver_oracle as so  # registered by tests/conftest.py
from hypothesis import given
from hypothesis import strategies as st

from agrilogic.diagnose import Claim, Diagnoser, MinimalCore, claims_of, diff
from agrilogic.errors import InputError
from agrilogic.facts import FactSet
from agrilogic.plan import Plan
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"
PLANS = sorted(EX.glob("*.plan.json"))


@pytest.fixture(scope="module")
def diag(rules: RuleSet) -> Diagnoser:
    return Diagnoser(rules)


def _facts(stem: str) -> FactSet:
    return so.facts_of(so.load_json(EX / f"{stem}.json"))


def _scene_of(plan_path: Path) -> str:
    return plan_path.name.split(".")[0].replace("_hallucinated", "_leaf_occlusion").replace(
        "_no_cooperation", "_leaf_occlusion")


def _claims(plan: dict[str, Any]) -> list[tuple[Any, ...]]:
    return [so.claim_of_atom(c.atom) for c in claims_of(Plan.from_json(plan))]


def _check_core(verifier: Verifier, facts: FactSet, plan: dict[str, Any], core: MinimalCore) -> None:
    w = so.World.of(facts)
    mine = [so.claim_of_atom(c.atom) for c in core.claims]
    assert mine, "a core is never empty"
    assert set(mine) <= set(_claims(plan)), "a core is made of the plan's own claims"
    assert len(set(mine)) == len(mine)
    assert so.witness(w, mine) is None, f"some valid plan makes every claim of the core {mine}"
    for k in range(len(mine)):
        rest = mine[:k] + mine[k + 1:]
        found = so.witness(w, rest)
        assert found is not None, f"the core {mine} is not minimal: {rest} is inconsistent too"
        assert verifier.check(facts, found).valid, found
    for v in core.violations:
        assert v.is_error and v.rule


def _check_fix(verifier: Verifier, facts: FactSet, plan: dict[str, Any], fix: dict[str, Any]) -> None:
    w = so.World.of(facts)
    assert set(fix) == {"fix", "cost", "diff"}
    assert verifier.check(facts, fix["fix"]).valid
    assert so.distance(plan, fix["fix"]) == fix["cost"], "the reported cost is the weighted edit"
    candidates = so.nearest_candidates(w, plan)
    nearest = min(candidates, key=lambda c: so.distance(plan, c))
    assert verifier.check(facts, nearest).valid
    assert fix["cost"] <= so.distance(plan, nearest), f"{nearest} is nearer than the fix"
    assert fix["cost"] == so.distance(plan, nearest)
    assert fix["diff"] == _expected_diff(plan, fix["fix"])


def _expected_diff(old: dict[str, Any], new: dict[str, Any]) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for k in ("task", "target_id", "cooperation"):
        if old[k] != new[k]:
            out.append({"field": k, "from": old[k], "to": new[k]})
    n = max(len(old["actions"]), len(new["actions"]))
    for k in range(n):
        x = old["actions"][k] if k < len(old["actions"]) else None
        y = new["actions"][k] if k < len(new["actions"]) else None
        if x != y:
            out.append({"field": f"actions[{k}]", "from": x, "to": y})
    for part in ("attributes", "relations"):
        a = [tuple(e) for e in old["evidence"][part]]
        b = [tuple(e) for e in new["evidence"][part]]
        out += [{"field": f"evidence.{part}", "from": list(e), "to": None} for e in sorted(set(a) - set(b), key=str)]
        out += [{"field": f"evidence.{part}", "from": None, "to": list(e)} for e in sorted(set(b) - set(a), key=str)]
    return out


# ---------------------------------------------------------------------------
# claims_of
# ---------------------------------------------------------------------------
def test_claims_of_lists_every_claim() -> None:
    plan = so.load_json(EX / "fig4_hallucinated.plan.json")
    labels = [c.label for c in claims_of(Plan.from_json(plan))]
    assert labels == ["task=harvest", "target_id=1", "cooperation=true",
                      "step 1: approach primary object 1", "step 2: push secondary object 9",
                      "the sequence ends after 2 actions", "step 2: displacement 0.080 m",
                      "evidence attr(1,ripe)", "evidence attr(4,flexible)",
                      "evidence rel(1,occluded,9)"]
    idle = claims_of(Plan.from_json(so.make_plan("idle", None, False, [])))
    assert [c.label for c in idle] == ["task=idle", "target_id=null", "cooperation=false",
                                      "the sequence ends after 0 actions"]
    assert all(isinstance(c, Claim) for c in idle)
    assert str(idle[1].atom) == "cand_no_target"


# ---------------------------------------------------------------------------
# Minimal cores
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("path", PLANS, ids=lambda p: p.stem)
def test_valid_example_plans_have_no_core(diag: Diagnoser, verifier: Verifier, path: Path) -> None:
    facts = _facts(_scene_of(path))
    plan = so.load_json(path)
    core = diag.minimal_core(facts, plan)
    if verifier.check(facts, plan).valid:
        assert core is None
    else:
        assert core is not None
        _check_core(verifier, facts, plan, core)


def test_hallucinated_plan_core_is_the_push_on_a_missing_object(diag: Diagnoser, verifier: Verifier) -> None:
    facts = _facts("fig4_leaf_occlusion")
    plan = so.load_json(EX / "fig4_hallucinated.plan.json")
    core = diag.minimal_core(facts, plan)
    assert core is not None
    _check_core(verifier, facts, plan, core)
    assert [c.label for c in core.claims] == ["step 2: push secondary object 9"]
    assert [v.code for v in core.violations] == ["unknown_action_object"]
    out = core.to_json()
    assert out == {"core": ["step 2: push secondary object 9"], "atoms": ["cand_action(2,push,secondary,9)"],
                   "violations": [core.violations[0].to_json()]}
    assert out["violations"][0]["rule"].startswith("asp/verify/fact.lp:")


def test_a_two_claim_core(diag: Diagnoser, verifier: Verifier) -> None:
    """harvest and target 2 (a leaf) are each fine alone, not together."""
    facts = _facts("fig4_leaf_occlusion")
    plan = so.make_plan("harvest", 2, False, [so.act("approach", "primary", 2)])
    core = diag.minimal_core(facts, plan)
    assert core is not None
    _check_core(verifier, facts, plan, core)
    assert {c.label for c in core.claims} == {"task=harvest", "target_id=2"}
    assert "target_wrong_class" in {v.code for v in core.violations}


def test_cooperation_without_a_possible_push_is_a_core(diag: Diagnoser, verifier: Verifier) -> None:
    facts = _facts("harvest_rigid_stem")  # fruit 1 is occluded only by the rigid stem 2
    plan = so.make_plan("harvest", 1, True, [so.act("approach", "primary", 1)], [[1, "ripe"]])
    core = diag.minimal_core(facts, plan)
    assert core is not None
    _check_core(verifier, facts, plan, core)
    assert "cooperation=true" in {c.label for c in core.claims}


@so.SETTINGS
@given(st.data())
def test_minimal_cores_are_inconsistent_and_minimal(
    diag: Diagnoser, verifier: Verifier, data: st.DataObject
) -> None:
    facts = so.facts_of(data.draw(so.scenes()))
    w = so.World.of(facts)
    plan = so.edited_plan(data.draw, w)
    core = diag.minimal_core(facts, plan)
    if verifier.check(facts, plan).valid:
        assert core is None
    elif so.witness(w, _claims(plan)) is None:
        assert core is not None, "the plan's claims cannot hold together, yet no core was found"
        _check_core(verifier, facts, plan, core)
    # else: only an omission makes the plan invalid (see the xfail test below)


def test_an_invalid_plan_always_has_a_core(diag: Diagnoser, verifier: Verifier) -> None:
    facts = _facts("fig4_leaf_occlusion")
    plan = so.make_plan("harvest", 1, False, [], [[1, "ripe"]])  # no approach
    assert not verifier.check(facts, plan).valid
    assert diag.minimal_core(facts, plan) is not None


def test_minimal_core_of_a_schema_invalid_plan_is_an_input_error(diag: Diagnoser) -> None:
    with pytest.raises(InputError):
        diag.minimal_core(_facts("fig4_leaf_occlusion"), {"task": "harvest"})


# ---------------------------------------------------------------------------
# Nearest fixes
# ---------------------------------------------------------------------------
def test_fix_of_the_hallucinated_plan(diag: Diagnoser, verifier: Verifier) -> None:
    facts = _facts("fig4_leaf_occlusion")
    plan = so.load_json(EX / "fig4_hallucinated.plan.json")
    fix = diag.nearest_fix(facts, plan)
    _check_fix(verifier, facts, plan, fix)
    assert fix["cost"] == 6  # two action positions (2 + 2), two non-FACT evidence items (1 + 1)
    assert fix["fix"]["task"] == "harvest" and fix["fix"]["target_id"] == 1 and fix["fix"]["cooperation"]
    assert [(a["primitive"], a["object_id"]) for a in fix["fix"]["actions"]] == [("push", 2), ("approach", 1)]
    assert {d["field"] for d in fix["diff"]} == {"actions[0]", "actions[1]", "evidence.attributes",
                                                 "evidence.relations"}
    assert {"field": "evidence.attributes", "from": [4, "flexible"], "to": None} in fix["diff"]
    assert {"field": "evidence.relations", "from": [1, "occluded", 9], "to": None} in fix["diff"]


@pytest.mark.parametrize(
    ("scene", "plan", "cost", "fields"),
    [
        # no unripe fruit to thin: changing the task (16) is the only way
        ("harvest_rigid_stem", so.make_plan("thin", 1, False, [so.act("approach", "primary", 1)]), 16, {"task"}),
        # the unripe fruit 5 can be thinned: target (8) + the approach (2) beat the task (16)
        ("fig4_leaf_occlusion", so.make_plan("thin", 1, False, [so.act("approach", "primary", 1)]), 10,
         {"target_id", "actions[0]"}),
        # a push on the rigid stem: push the occluding leaf instead (one action edit)
        ("fig4_leaf_occlusion",
         so.make_plan("harvest", 1, True, [so.act("push", "secondary", 4, 0.08), so.act("approach", "primary", 1)]),
         2, {"actions[0]"}),
        # a push on the rigid stem that occludes the target: drop it and cooperation (4 + 2 + 2)
        ("harvest_rigid_stem",
         so.make_plan("harvest", 1, True, [so.act("push", "secondary", 2, 0.08), so.act("approach", "primary", 1)]),
         4 + 2 + 2, {"cooperation", "actions[0]", "actions[1]"}),
        # an out-of-range displacement: one minor edit
        ("fig4_leaf_occlusion",
         so.make_plan("harvest", 1, True, [so.act("push", "secondary", 2, 0.5), so.act("approach", "primary", 1)]),
         1, {"actions[0]"}),
        # the wrong arm on the approach: one action edit
        ("fig4_leaf_occlusion", so.make_plan("harvest", 1, False, [so.act("approach", "secondary", 1)]), 2,
         {"actions[0]"}),
        # evidence that is no FACT: one minor edit per item
        ("fig4_leaf_occlusion", so.make_plan("harvest", 1, False, [so.act("approach", "primary", 1)],
                                             [[1, "ripe"], [1, "unripe"]], [[1, "near", 2]]), 2,
         {"evidence.attributes", "evidence.relations"}),
    ],
    ids=["task", "target", "push-leaf", "drop-push", "displacement", "arm", "evidence"],
)
def test_fix_weights(
    diag: Diagnoser, verifier: Verifier, scene: str, plan: dict[str, Any], cost: int, fields: set[str]
) -> None:
    facts = _facts(scene)
    fix = diag.nearest_fix(facts, plan)
    _check_fix(verifier, facts, plan, fix)
    assert fix["cost"] == cost
    assert {d["field"] for d in fix["diff"]} == fields


@so.SETTINGS
@given(st.data())
def test_nearest_fixes_are_valid_and_no_farther_than_any_valid_plan(
    diag: Diagnoser, verifier: Verifier, data: st.DataObject
) -> None:
    facts = so.facts_of(data.draw(so.scenes()))
    w = so.World.of(facts)
    plan = so.with_displacements(so.near_plan(data.draw, w))
    fix = diag.nearest_fix(facts, plan)
    _check_fix(verifier, facts, plan, fix)
    if verifier.check(facts, plan).valid:
        assert fix["cost"] == 0 and fix["diff"] == []
        assert so.key(fix["fix"]) == so.key(plan)


@pytest.mark.parametrize("path", PLANS, ids=lambda p: p.stem)
def test_a_valid_plans_fix_is_itself(diag: Diagnoser, verifier: Verifier, path: Path) -> None:
    facts = _facts(_scene_of(path))
    plan = so.load_json(path)
    fix = diag.nearest_fix(facts, plan)
    _check_fix(verifier, facts, plan, fix)
    if verifier.check(facts, plan).valid:
        assert fix["cost"] == 0
        assert fix["diff"] == []
        assert fix["fix"] == _normalised(plan)


def _normalised(plan: dict[str, Any]) -> dict[str, Any]:
    ev = plan.get("evidence") or {}
    return {**plan, "evidence": {"attributes": sorted(ev.get("attributes", [])),
                                 "relations": sorted(ev.get("relations", []))}}


def test_valid_plan_without_displacement_fix_has_no_diff(diag: Diagnoser, verifier: Verifier) -> None:
    facts = _facts("fig4_leaf_occlusion")
    plan = so.make_plan("harvest", 1, True, [so.act("push", "secondary", 2), so.act("approach", "primary", 1)])
    assert verifier.check(facts, plan).valid
    fix = diag.nearest_fix(facts, plan)
    assert fix["cost"] == 0
    assert fix["diff"] == []


def test_nearest_fix_of_a_schema_invalid_plan_is_an_input_error(diag: Diagnoser) -> None:
    with pytest.raises(InputError):
        diag.nearest_fix(_facts("fig4_leaf_occlusion"), {"task": "harvest", "target_id": "1"})


# ---------------------------------------------------------------------------
# diff
# ---------------------------------------------------------------------------
def test_diff_entries() -> None:
    old = so.make_plan("harvest", 1, True, [so.act("push", "secondary", 2, 0.08), so.act("approach", "primary", 1)],
                       [[1, "ripe"], [4, "flexible"]], [[1, "occluded", 2]])
    new = so.make_plan("prune", 2, False, [so.act("approach", "primary", 2)], [[1, "ripe"], [2, "flexible"]])
    assert diff(old, new) == [
        {"field": "task", "from": "harvest", "to": "prune"},
        {"field": "target_id", "from": 1, "to": 2},
        {"field": "cooperation", "from": True, "to": False},
        {"field": "actions[0]", "from": old["actions"][0], "to": new["actions"][0]},
        {"field": "actions[1]", "from": old["actions"][1], "to": None},
        {"field": "evidence.attributes", "from": [4, "flexible"], "to": None},
        {"field": "evidence.attributes", "from": None, "to": [2, "flexible"]},
        {"field": "evidence.relations", "from": [1, "occluded", 2], "to": None},
    ]
    assert diff(old, old) == []
    assert diff(new, old)[4] == {"field": "actions[1]", "from": None, "to": old["actions"][1]}
