"""Ver(.): every violation code of asp/verify/*.lp triggered by a plan built for it, and not
triggered by a near-identical correct plan; schema violations; the hallucination flag; the
``rule`` location and the repair messages."""

from __future__ import annotations

import copy
import re
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from agrilogic.facts import FactSet, build_facts
from agrilogic.plan import Action, Plan
from agrilogic.scene import load_scene, read_json
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import CheckResult, Verifier
from agrilogic.violation import Violation

ROOT = Path(__file__).resolve().parents[1]


def _push(j: int, d: float | None = 0.08, arm: str = "secondary") -> dict[str, Any]:
    out: dict[str, Any] = {"primitive": "push", "arm": arm, "object_id": j}
    if d is not None:
        out["displacement"] = d
    return out


def _app(i: int, arm: str = "primary") -> dict[str, Any]:
    return {"primitive": "approach", "arm": arm, "object_id": i}


def _plan(
    task: str,
    target: int | None,
    coop: bool,
    actions: list[dict[str, Any]],
    attrs: list[list[Any]] | None = None,
    rels: list[list[Any]] | None = None,
) -> dict[str, Any]:
    return {
        "task": task,
        "target_id": target,
        "cooperation": coop,
        "actions": actions,
        "evidence": {"attributes": attrs or [], "relations": rels or []},
    }


def _o(i: int, cls: str, attrs: list[str] | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"id": i, "class": cls, "bbox": [10 * i, 10, 10 * i + 40, 50]}
    if attrs:
        out["attributes"] = attrs
    return out


def _r(s: int, p: str, o: int) -> dict[str, Any]:
    return {"subject": s, "predicate": p, "object": o}


#: 1 ripe fruit occluded by leaf 2; 5 unripe fruit occluded by leaf 6 and stem 4; 7 a free leaf.
SCENE_S = {
    "scene_id": "verify-s",
    "objects": [
        _o(1, "fruit", ["red"]),
        _o(2, "leaf"),
        _o(3, "pedicel"),
        _o(4, "stem"),
        _o(5, "fruit", ["green"]),
        _o(6, "leaf"),
        _o(7, "leaf"),
    ],
    "relations": [
        _r(1, "occluded", 2),
        _r(1, "attached_to", 3),
        _r(3, "attached_to", 4),
        _r(5, "occluded", 6),
        _r(5, "occluded", 4),
        _r(2, "in_front_of", 1),
        _r(5, "near", 1),
    ],
}
#: ripe fruit 1 behind six leaves 2..7
SCENE_6 = {
    "scene_id": "verify-6",
    "objects": [_o(1, "fruit", ["red"])] + [_o(i, "leaf") for i in range(2, 8)],
    "relations": [_r(1, "occluded", i) for i in range(2, 8)],
}
SCENES = {"S": SCENE_S, "S6": SCENE_6}

#: Correct plans (all valid). rigid_occluder is a warning on THIN.
HARVEST = _plan("harvest", 1, True, [_push(2), _app(1)], [[1, "ripe"], [2, "flexible"]], [[1, "occluded", 2]])
THIN = _plan(
    "thin",
    5,
    True,
    [_push(6), _app(5)],
    [[5, "unripe"], [6, "flexible"]],
    [[5, "occluded", 6], [5, "occluded", 4]],
)
PRUNE = _plan("prune", 7, False, [_app(7)], [[7, "flexible"]])
IDLE = _plan("idle", None, False, [])
HARVEST_NOCOOP = _plan("harvest", 1, False, [_app(1)], [[1, "ripe"]])


def _with(base: dict[str, Any], **changes: Any) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, value in changes.items():
        if key == "ev_attrs":
            out["evidence"]["attributes"] += value
        elif key == "ev_rels":
            out["evidence"]["relations"] += value
        else:
            out[key] = value
    return out


# (label, code, scene, bad plan, good plan, step, objects the violation names, message fragments)
CASES: list[tuple[str, str, str, dict[str, Any], dict[str, Any], int | None, tuple[int, ...], tuple[str, ...]]] = [
    # ---- fact (C_fact) ----
    (
        "unknown_target",
        "unknown_target",
        "S",
        _with(HARVEST, target_id=99),
        HARVEST,
        None,
        (99,),
        ("99",),
    ),
    (
        "unknown_action_object",
        "unknown_action_object",
        "S",
        _with(HARVEST, actions=[_push(98), _app(1)]),
        HARVEST,
        1,
        (98,),
        ("step 1", "98"),
    ),
    (
        "evidence_unknown_object/attr",
        "evidence_unknown_object",
        "S",
        _with(HARVEST, ev_attrs=[[97, "ripe"]]),
        HARVEST,
        None,
        (97,),
        ("97",),
    ),
    (
        "evidence_unknown_object/rel-subject",
        "evidence_unknown_object",
        "S",
        _with(HARVEST, ev_rels=[[96, "occluded", 2]]),
        HARVEST,
        None,
        (96,),
        ("96",),
    ),
    (
        "evidence_unknown_object/rel-object",
        "evidence_unknown_object",
        "S",
        _with(HARVEST, ev_rels=[[1, "occluded", 95]]),
        HARVEST,
        None,
        (95,),
        ("95",),
    ),
    (
        "evidence_unknown_attribute",
        "evidence_unknown_attribute",
        "S",
        _with(HARVEST, ev_attrs=[[1, "shiny"]]),
        HARVEST,
        None,
        (1,),
        ("shiny",),
    ),
    (
        "evidence_unknown_attribute/string",
        "evidence_unknown_attribute",
        "S",
        _with(HARVEST, ev_attrs=[[1, "Very Ripe"]]),
        HARVEST,
        None,
        (1,),
        ("Very Ripe",),
    ),
    (
        "evidence_attr_not_fact",
        "evidence_attr_not_fact",
        "S",
        _with(HARVEST, ev_attrs=[[1, "unripe"]]),
        HARVEST,
        None,
        (1,),
        ("attr(1,unripe)",),
    ),
    (
        "evidence_attr_not_fact/rigidity",
        "evidence_attr_not_fact",
        "S",
        _with(HARVEST, ev_attrs=[[2, "rigid"]]),
        HARVEST,
        None,
        (2,),
        ("attr(2,rigid)",),
    ),
    (
        "evidence_unknown_predicate",
        "evidence_unknown_predicate",
        "S",
        _with(HARVEST, ev_rels=[[1, "hides", 2]]),
        HARVEST,
        None,
        (1,),
        ("hides",),
    ),
    (
        "evidence_rel_not_fact",
        "evidence_rel_not_fact",
        "S",
        _with(HARVEST, ev_rels=[[1, "near", 2]]),
        HARVEST,
        None,
        (1, 2),
        ("rel(1,near,2)",),
    ),
    # subject-centric: <2, occluded, 1> is not <1, occluded, 2>
    (
        "evidence_rel_not_fact/direction",
        "evidence_rel_not_fact",
        "S",
        _with(HARVEST, ev_rels=[[2, "occluded", 1]]),
        HARVEST,
        None,
        (2, 1),
        ("rel(2,occluded,1)",),
    ),
    # ---- precondition (PSR) ----
    (
        "missing_target",
        "missing_target",
        "S",
        _with(HARVEST_NOCOOP, target_id=None),
        HARVEST_NOCOOP,
        None,
        (),
        ("harvest", "target_id"),
    ),
    (
        "target_wrong_class/harvest-leaf",
        "target_wrong_class",
        "S",
        _plan("harvest", 7, False, [_app(7)]),
        _plan("prune", 7, False, [_app(7)]),
        None,
        (7,),
        ("7", "leaf", "obj(7,fruit)"),
    ),
    (
        "target_wrong_class/prune-fruit",
        "target_wrong_class",
        "S",
        _plan("prune", 1, True, [_push(2), _app(1)]),
        HARVEST,
        None,
        (1,),
        ("obj(1,leaf)",),
    ),
    (
        "target_missing_attribute/harvest-unripe",
        "target_missing_attribute",
        "S",
        _with(THIN, task="harvest"),
        THIN,
        None,
        (5,),
        ("5", "attr(5,ripe)"),
    ),
    (
        "target_missing_attribute/thin-ripe",
        "target_missing_attribute",
        "S",
        _with(HARVEST, task="thin"),
        HARVEST,
        None,
        (1,),
        ("attr(1,unripe)",),
    ),
    (
        "idle_with_target",
        "idle_with_target",
        "S",
        _with(IDLE, target_id=1),
        IDLE,
        None,
        (1,),
        ("1", "null"),
    ),
    (
        "idle_with_actions",
        "idle_with_actions",
        "S",
        _with(IDLE, actions=[_app(1)]),
        IDLE,
        1,
        (),
        ("step 1",),
    ),
    (
        "push_not_flexible",
        "push_not_flexible",
        "S",
        _with(THIN, actions=[_push(4), _app(5)]),
        THIN,
        1,
        (4,),
        ("step 1", "4", "stem", "attr(4,flexible)"),
    ),
    (
        "push_not_occluder",
        "push_not_occluder",
        "S",
        _with(HARVEST, actions=[_push(7), _app(1)]),
        HARVEST,
        1,
        (7, 1),
        ("step 1", "7", "rel(1,occluded,7)"),
    ),
    (
        "push_on_target",
        "push_on_target",
        "S",
        _with(HARVEST, actions=[_push(1), _app(1)]),
        HARVEST,
        1,
        (1,),
        ("step 1", "1"),
    ),
    (
        "push_displacement_range/low",
        "push_displacement_range",
        "S",
        _with(HARVEST, actions=[_push(2, 0.005), _app(1)]),
        _with(HARVEST, actions=[_push(2, 0.01), _app(1)]),
        1,
        (2,),
        ("step 1", "5"),
    ),
    (
        "push_displacement_range/high",
        "push_displacement_range",
        "S",
        _with(HARVEST, actions=[_push(2, 0.5), _app(1)]),
        _with(HARVEST, actions=[_push(2, 0.2), _app(1)]),
        1,
        (2,),
        ("step 1", "500"),
    ),
    (
        "approach_not_target",
        "approach_not_target",
        "S",
        _with(HARVEST, actions=[_push(2), _app(5)]),
        HARVEST,
        2,
        (5,),
        ("step 2", "5", "1"),
    ),
    (
        "coop_without_push",
        "coop_without_push",
        "S",
        _with(HARVEST_NOCOOP, cooperation=True),
        HARVEST_NOCOOP,
        None,
        (),
        ("cooperation",),
    ),
    (
        "push_without_coop",
        "push_without_coop",
        "S",
        _with(HARVEST, cooperation=False),
        HARVEST,
        1,
        (2,),
        ("step 1", "2"),
    ),
    ("rigid_occluder", "rigid_occluder", "S", THIN, HARVEST, None, (4,), ("4", "stem")),
    (
        "unpushed_flexible_occluder",
        "unpushed_flexible_occluder",
        "S",
        HARVEST_NOCOOP,
        HARVEST,
        None,
        (2,),
        ("2", "rel(1,occluded,2)"),
    ),
    # ---- sequence (CAS) ----
    (
        "missing_approach",
        "missing_approach",
        "S",
        _with(HARVEST, actions=[_push(2)]),
        HARVEST,
        None,
        (),
        ("harvest", "approach"),
    ),
    (
        "multiple_approach",
        "multiple_approach",
        "S",
        _with(HARVEST, actions=[_push(2), _app(1), _app(1)]),
        HARVEST,
        3,
        (1,),
        ("step 3",),
    ),
    (
        "push_after_approach",
        "push_after_approach",
        "S",
        _with(HARVEST, actions=[_app(1), _push(2)]),
        HARVEST,
        2,
        (2,),
        ("step 2", "2"),
    ),
    (
        "repeated_push",
        "repeated_push",
        "S",
        _with(HARVEST, actions=[_push(2), _push(2), _app(1)]),
        HARVEST,
        2,
        (2,),
        ("step 2", "2"),
    ),
    (
        "wrong_arm/push",
        "wrong_arm",
        "S",
        _with(HARVEST, actions=[_push(2, arm="primary"), _app(1)]),
        HARVEST,
        1,
        (2,),
        ("step 1", "secondary"),
    ),
    (
        "wrong_arm/approach",
        "wrong_arm",
        "S",
        _with(HARVEST, actions=[_push(2), _app(1, arm="secondary")]),
        HARVEST,
        2,
        (1,),
        ("step 2", "primary"),
    ),
    (
        "too_many_actions",
        "too_many_actions",
        "S6",
        _plan("harvest", 1, True, [_push(i) for i in range(2, 8)] + [_app(1)]),
        _plan("harvest", 1, True, [_push(i) for i in range(2, 7)] + [_app(1)]),
        None,
        (),
        ("6",),
    ),
]
IDS = [c[0] for c in CASES]


@pytest.fixture(scope="module")
def facts(b: SimpleNamespace) -> dict[str, FactSet]:
    return {k: b.facts_of(v) for k, v in SCENES.items()}


def _check(verifier: Verifier, facts: dict[str, FactSet], scene: str, plan: Any) -> CheckResult:
    return verifier.check(facts[scene], plan)


def _statement(rule: str) -> str:
    """The whole statement that starts at a FILE:LINE location (up to its final period)."""
    file, line = rule.rsplit(":", 1)
    path = Path(file) if Path(file).is_absolute() else ROOT / file
    lines = path.read_text(encoding="utf-8").splitlines()[int(line) - 1 :]
    out = []
    for text in lines:
        out.append(text)
        if re.search(r"\.\s*(%.*)?$", text):
            break
    return "\n".join(out)


@pytest.mark.parametrize(
    "plan",
    [HARVEST, THIN, PRUNE, IDLE, HARVEST_NOCOOP],
    ids=["harvest", "thin", "prune", "idle", "harvest-nocoop"],
)
def test_correct_plans_are_valid(verifier: Verifier, facts: dict[str, FactSet], plan: dict[str, Any]) -> None:
    result = _check(verifier, facts, "S", plan)
    assert result.valid, [v.to_json() for v in result.violations]
    assert not result.hallucination
    assert result.errors == ()


def test_the_correct_plans_have_the_expected_warnings(verifier: Verifier, facts: dict[str, FactSet]) -> None:
    assert _check(verifier, facts, "S", HARVEST).violations == ()
    assert _check(verifier, facts, "S", PRUNE).violations == ()
    assert _check(verifier, facts, "S", IDLE).violations == ()
    assert {v.code for v in _check(verifier, facts, "S", THIN).violations} == {"rigid_occluder"}
    assert {v.code for v in _check(verifier, facts, "S", HARVEST_NOCOOP).violations} == {"unpushed_flexible_occluder"}


@pytest.mark.parametrize(("label", "code", "scene", "bad", "good", "step", "objects", "fragments"), CASES, ids=IDS)
def test_violation_triggered(
    verifier: Verifier,
    rules: RuleSet,
    facts: dict[str, FactSet],
    label: str,
    code: str,
    scene: str,
    bad: dict[str, Any],
    good: dict[str, Any],
    step: int | None,
    objects: tuple[int, ...],
    fragments: tuple[str, ...],
) -> None:
    result = _check(verifier, facts, scene, bad)
    hits = [v for v in result.violations if v.code == code]
    assert hits, (label, [v.code for v in result.violations])
    v = hits[0]
    info = rules.checks()[code]
    assert v.category == info.category
    assert v.severity == info.severity
    assert v.step == step
    assert set(objects) <= set(v.objects), (v.objects, objects)
    for frag in fragments:
        assert frag in v.message, (frag, v.message)
    assert "{" not in v.message and "}" not in v.message  # template fully filled
    # the rule field points at a rule that derives this code
    assert v.rule in info.locations
    assert f"violation({code}," in read_line(v.rule).replace(" ", "")
    # verdict and hallucination follow from the violations
    assert result.valid == (not any(x.severity == "error" for x in result.violations))
    assert result.hallucination == any(x.category == "fact" for x in result.violations)


@pytest.mark.parametrize(("label", "code", "scene", "bad", "good", "step", "objects", "fragments"), CASES, ids=IDS)
def test_violation_not_triggered_by_near_identical_plan(
    verifier: Verifier,
    facts: dict[str, FactSet],
    label: str,
    code: str,
    scene: str,
    bad: dict[str, Any],
    good: dict[str, Any],
    step: int | None,
    objects: tuple[int, ...],
    fragments: tuple[str, ...],
) -> None:
    result = _check(verifier, facts, scene, good)
    assert code not in {v.code for v in result.violations}, label
    assert result.valid, [v.to_json() for v in result.violations]
    assert not result.hallucination


def read_line(rule: str) -> str:
    file, line = rule.rsplit(":", 1)
    path = Path(file) if Path(file).is_absolute() else ROOT / file
    return path.read_text(encoding="utf-8").splitlines()[int(line) - 1]


def test_every_code_is_covered(rules: RuleSet) -> None:
    covered = {c[1] for c in CASES}
    assert set(rules.checks()) == covered


def test_fact_violation_iff_hallucination(verifier: Verifier, facts: dict[str, FactSet]) -> None:
    for _label, _code, scene, bad, _good, *_ in CASES:
        r = _check(verifier, facts, scene, bad)
        assert r.hallucination == any(v.category == "fact" for v in r.violations)
    fact_cases = [
        c for c in CASES if c[1] in {"unknown_target", "unknown_action_object"} or c[1].startswith("evidence_")
    ]
    assert all(_check(verifier, facts, c[2], c[3]).hallucination for c in fact_cases)
    non_fact = [c for c in CASES if c not in fact_cases]
    assert not any(_check(verifier, facts, c[2], c[3]).hallucination for c in non_fact)


def test_warnings_do_not_invalidate(verifier: Verifier, facts: dict[str, FactSet]) -> None:
    r = _check(verifier, facts, "S", THIN)
    assert r.valid and r.violations and all(v.severity == "warning" for v in r.violations)


def test_fig4_example_plans(verifier: Verifier) -> None:
    f = build_facts(load_scene(ROOT / "examples" / "fig4_leaf_occlusion.json"))
    ok = verifier.check(f, read_json(ROOT / "examples" / "fig4_leaf_occlusion.plan.json"))
    assert ok.valid and ok.violations == ()
    bad = verifier.check(f, read_json(ROOT / "examples" / "fig4_hallucinated.plan.json"))
    assert not bad.valid and bad.hallucination
    assert {
        "unknown_action_object",
        "evidence_attr_not_fact",
        "evidence_unknown_object",
        "push_after_approach",
    } <= {v.code for v in bad.violations}
    nocoop = verifier.check(f, read_json(ROOT / "examples" / "fig4_no_cooperation.plan.json"))
    assert nocoop.valid and {v.code for v in nocoop.violations} == {"unpushed_flexible_occluder"}


# ---------------------------------------------------------------------------
# Schema violations through the verifier
# ---------------------------------------------------------------------------
SCHEMA_BAD = [
    ("missing field", {k: v for k, v in HARVEST.items() if k != "cooperation"}, "missing_field"),
    ("extra field", {**HARVEST, "why": "because"}, "extra_field"),
    ("wrong type", {**HARVEST, "target_id": "1"}, "wrong_type"),
    ("unknown task", {**HARVEST, "task": "pick"}, "unknown_token"),
    (
        "unknown primitive",
        {**HARVEST, "actions": [{"primitive": "cut", "arm": "primary", "object_id": 1}]},
        "unknown_token",
    ),
    (
        "unknown arm",
        {**HARVEST, "actions": [{"primitive": "approach", "arm": "third", "object_id": 1}]},
        "unknown_token",
    ),
    ("not an object", ["harvest", 1], "wrong_type"),
]


@pytest.mark.parametrize(("label", "raw", "code"), SCHEMA_BAD, ids=[c[0] for c in SCHEMA_BAD])
def test_schema_violations_stop_before_the_rules(
    verifier: Verifier, facts: dict[str, FactSet], label: str, raw: Any, code: str
) -> None:
    r = _check(verifier, facts, "S", raw)
    assert not r.valid
    assert not r.hallucination  # a schema failure is not C_fact
    assert {v.category for v in r.violations} == {"schema"}
    assert code in {v.code for v in r.violations}
    assert r.plan is None


def test_json_shape(verifier: Verifier, facts: dict[str, FactSet]) -> None:
    bad = _with(HARVEST, target_id=99, actions=[_app(1), _push(2)])
    js = _check(verifier, facts, "S", bad).to_json()
    assert set(js) == {"valid", "hallucination", "violations"}
    assert js["valid"] is False and js["hallucination"] is True
    required = {"category", "severity", "code", "message", "objects", "rule"}
    for v in js["violations"]:
        assert required <= set(v) <= required | {"step", "detail"}
        assert v["category"] in {"schema", "fact", "precondition", "sequence", "feasibility"}
        assert v["severity"] in {"error", "warning"}
        assert all(isinstance(i, int) for i in v["objects"])
        assert re.fullmatch(r"asp/[\w/]+\.lp:\d+", v["rule"]), v["rule"]
    # a stable order: by category, then step
    order = ["schema", "fact", "precondition", "sequence", "feasibility"]
    keys = [(order.index(v["category"]), v.get("step", 0)) for v in js["violations"]]
    assert keys == sorted(keys)


def test_check_is_deterministic(verifier: Verifier, facts: dict[str, FactSet]) -> None:
    bad = _with(HARVEST, target_id=99, actions=[_app(5), _push(7), _push(7)], ev_attrs=[[3, "ripe"]])
    a = _check(verifier, facts, "S", bad).to_json()
    for _ in range(3):
        assert _check(verifier, facts, "S", copy.deepcopy(bad)).to_json() == a


def test_support_of_a_valid_plan(verifier: Verifier, facts: dict[str, FactSet]) -> None:
    r = _check(verifier, facts, "S", HARVEST)
    assert ("target", "attr(1,ripe)") in r.support
    assert ("target", "obj(1,fruit)") in r.support
    assert ("step(1)", "rel(1,occluded,2)") in r.support
    assert ("step(1)", "attr(2,flexible)") in r.support
    assert ("evidence", "rel(1,occluded,2)") in r.support


def test_max_actions_constant_is_respected(facts: dict[str, FactSet]) -> None:
    seven = _plan("harvest", 1, True, [_push(i) for i in range(2, 8)] + [_app(1)])
    relaxed = Verifier(RuleSet.load(consts=["max_actions=7"]))
    assert relaxed.check(facts["S6"], seven).valid
    strict = Verifier(RuleSet.load(consts=["max_actions=1"]))
    assert "too_many_actions" in {v.code for v in strict.check(facts["S"], HARVEST).violations}


# ---------------------------------------------------------------------------
# Known bugs
# ---------------------------------------------------------------------------
#: Plans that trigger one code through different situations. When a code is derived by several
#: rules, each situation must report the rule that fired, not the first rule of the code.
SAME_CODE_VARIANTS = {
    "push_displacement_range": [
        _with(HARVEST, actions=[_push(2, 0.005), _app(1)]),
        _with(HARVEST, actions=[_push(2, 0.5), _app(1)]),
    ],
    "evidence_unknown_object": [
        _with(HARVEST, ev_attrs=[[97, "ripe"]]),
        _with(HARVEST, ev_rels=[[96, "occluded", 2]]),
        _with(HARVEST, ev_rels=[[1, "occluded", 95]]),
    ],
}


@pytest.mark.parametrize("code", sorted(SAME_CODE_VARIANTS))
def test_rule_points_at_the_rule_that_fired(
    verifier: Verifier, rules: RuleSet, facts: dict[str, FactSet], code: str
) -> None:
    reported = []
    for plan in SAME_CODE_VARIANTS[code]:
        (v,) = [v for v in _check(verifier, facts, "S", plan).violations if v.code == code]
        assert v.rule in rules.checks()[code].locations
        assert _statement(v.rule).replace(" ", "").startswith(f"violation({code},")
        reported.append(v.rule)
    locations = rules.checks()[code].locations
    if len(locations) > 1:  # several rules: the situations must not all blame the first one
        assert len(set(reported)) > 1, (code, reported, locations)


@pytest.mark.parametrize("where", ["attributes", "relations"])
def test_keyword_token_in_evidence_is_a_fact_violation(
    verifier: Verifier, facts: dict[str, FactSet], where: str
) -> None:
    bad = _with(HARVEST, ev_attrs=[[1, "not"]]) if where == "attributes" else _with(HARVEST, ev_rels=[[1, "not", 2]])
    r = _check(verifier, facts, "S", bad)
    assert r.hallucination and not r.valid


def test_huge_target_id_is_a_violation(verifier: Verifier, facts: dict[str, FactSet]) -> None:
    r = _check(verifier, facts, "S", _with(HARVEST, target_id=2**40))
    assert not r.valid


# ---------------------------------------------------------------------------
# Typed plans (the planners' path) and merging the gate's violations
# ---------------------------------------------------------------------------
def _fig4() -> FactSet:
    return build_facts(load_scene(ROOT / "examples" / "fig4_leaf_occlusion.json"))


def test_a_typed_plan_gets_the_verdict_of_its_json(verifier: Verifier) -> None:
    facts = _fig4()
    raw = read_json(ROOT / "examples" / "fig4_no_cooperation.plan.json")
    typed = Plan.from_json(raw)
    assert verifier.check_plan(facts, typed) == verifier.check(facts, raw) == verifier.check(facts, typed)


def test_a_typed_plan_still_meets_the_schema_bounds(verifier: Verifier) -> None:
    """A planner's plan can break a bound (here a -c displacement over 1 m): a schema violation."""
    facts = _fig4()
    far = Plan("harvest", 1, True, (Action("push", "secondary", 2, 2.0), Action("approach", "primary", 1)))
    result = verifier.check_plan(facts, far)
    assert not result.valid and result.plan is None
    assert result == verifier.check(facts, far.to_json())
    assert [v.code for v in result.violations] == ["out_of_range"]


def test_merged_equals_checking_again_with_the_extra_violations(verifier: Verifier) -> None:
    facts = _fig4()
    raw = read_json(ROOT / "examples" / "fig4_leaf_occlusion.plan.json")
    gate = (Violation("feasibility", "error", "no_path", "no path", (1,), "test", 2),
            Violation("feasibility", "warning", "bad_depth", "unplaced", (9,), "test"))
    once = verifier.check(facts, raw)
    assert verifier.merged(once, gate) == verifier.check(facts, raw, extra=gate)
    assert verifier.merged(once, ()) is once


@pytest.mark.parametrize("inner", ["x", "target"])
def test_a_detail_term_nested_500_deep_is_a_bounded_violation_not_an_internal_error(tmp_path: Path,
                                                                                     inner: str) -> None:
    """Issue 31, item 10: a user rule's detail term 500 levels deep was a RecursionError (exit 3)."""
    term = inner
    for _ in range(500):
        term = f"f({term})"
    rules = tmp_path / "deep.lp"
    rules.write_text(f'violation_kind(deep_detail, precondition, error, "deep {{detail}}").\n'
                     f"violation(deep_detail, 0, 1, {term}).\n")
    facts = build_facts(load_scene(ROOT / "examples" / "fig4_leaf_occlusion.json"))
    plan = read_json(ROOT / "examples" / "fig4_leaf_occlusion.plan.json")
    found = [v for v in Verifier(RuleSet.load([str(rules)])).check(facts, plan).violations if v.code == "deep_detail"]
    assert len(found) == 1 and found[0].detail is not None
    assert len(found[0].message) < 2100 and found[0].detail.startswith("f(f(f(")
    if inner == "target":  # the plan's target id is still written in, however deep
        assert found[0].detail.endswith("f(1)" + ")" * 499) and "target" not in found[0].detail
