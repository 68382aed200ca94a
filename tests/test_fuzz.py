"""Fuzzing the two input schemas in-process (hypothesis): well over 2,000 generated scene and plan
documents per run, each sent through the JSON reader, the scene loader, g(.), the rule planner and
the verifier. Two properties, over every document:

- no internal error: every failure is an AgrilogicError (the CLI's exit 2), never another exception
  (the CLI's exit 3);
- no plan is accepted on an object that is not in the input: a valid verdict, and the rule
  planner's plan, cite only ids of the FACT set, and those are ids of the input scene.

Documents are near the schemas on purpose (the right keys, with each value sometimes of the wrong
type, NaN, Infinity, an integer far outside 32 bits, a control character, a hostile string, or
arbitrary JSON nested past the depth bound), so most reach deep into the pipeline.
"""

from __future__ import annotations

import copy
import json
import math
from types import SimpleNamespace
from typing import Any

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from agrilogic import jsonio
from agrilogic.errors import AgrilogicError
from agrilogic.facts import FactSet, build_facts
from agrilogic.ontology import Ontology
from agrilogic.planners.rules import RulePlanner
from agrilogic.scene import scene_from_json
from agrilogic.verify import Verifier

EXAMPLES_PER_SCHEMA = 1100  # two schemas: 2,200 documents per run
SETTINGS = settings(max_examples=EXAMPLES_PER_SCHEMA, deadline=None, derandomize=True, database=None,
                    suppress_health_check=list(HealthCheck))
ONTO = Ontology.load()
COUNT = {"scene": 0, "plan": 0}

HOSTILE_TEXT = ["", "\x00", "a\nb", "\ud800", '"', "#include \"/dev/zero\".", "obj(99,fruit).", "%", "not",
                "Ripe", "ripe ", "x" * 300]
weird_numbers = st.sampled_from([math.nan, math.inf, -math.inf, 2**31, -(2**31) - 1, 2**70, 10**400, -(10**30),
                                 1e300, -0.0, 0.5, 1.0000001, True, False])
leaf_values = st.one_of(
    st.none(), st.booleans(), st.integers(-10, 10), st.floats(allow_nan=True, allow_infinity=True), weird_numbers,
    st.text(max_size=8), st.sampled_from(HOSTILE_TEXT),
)
any_json = st.recursive(leaf_values, lambda kids: st.one_of(
    st.lists(kids, max_size=3), st.dictionaries(st.text(max_size=4), kids, max_size=3)), max_leaves=12)


def deep(levels: int) -> Any:
    value: Any = []
    for _ in range(levels):
        value = [value]
    return value


def hostile(draw: st.DrawFn) -> Any:
    return draw(st.one_of(leaf_values, any_json, st.builds(deep, st.just(jsonio.MAX_DEPTH + 2))))


def slots(value: Any) -> list[tuple[Any, Any]]:
    """Every (container, key or index) of a JSON value, in a stable order."""
    out: list[tuple[Any, Any]] = []
    stack = [value]
    while stack:
        item = stack.pop()
        pairs: list[tuple[Any, Any]] = []
        if isinstance(item, dict):
            pairs = list(item.items())
        elif isinstance(item, list):
            pairs = list(enumerate(item))
        for key, sub in pairs:
            out.append((item, key))
            stack.append(sub)
    return out


def mutate(draw: st.DrawFn, doc: Any) -> Any:
    """0-2 edits at random places: a value replaced by a hostile one, a key removed, a key added."""
    for _ in range(draw(st.integers(0, 2))):
        places = slots(doc)
        if not places:
            return hostile(draw) if draw(st.booleans()) else doc
        container, key = places[draw(st.integers(0, len(places) - 1))]
        edit = draw(st.integers(0, 5))
        if edit == 0 and isinstance(container, dict):
            del container[key]
        elif edit == 1 and isinstance(container, dict):
            container[draw(st.one_of(st.text(max_size=6), st.sampled_from(HOSTILE_TEXT)))] = hostile(draw)
        else:
            container[key] = hostile(draw)
    return doc


#: Valid plans on the two FACT sets of the plan fuzz (fig4_leaf_occlusion, prune_foliage), to mutate.
VALID_PLANS = (
    {"task": "harvest", "target_id": 1, "cooperation": True,
     "actions": [{"primitive": "push", "arm": "secondary", "object_id": 2, "displacement": 0.08},
                 {"primitive": "approach", "arm": "primary", "object_id": 1}],
     "evidence": {"attributes": [[1, "ripe"], [2, "flexible"]], "relations": [[1, "occluded", 2]]}},
    {"task": "prune", "target_id": 2, "cooperation": False,
     "actions": [{"primitive": "approach", "arm": "primary", "object_id": 2}]},
)
ids = st.one_of(st.integers(1, 8), st.integers(1, 8), st.integers(-(2**31), 2**31 - 1))
coord = st.one_of(st.integers(0, 700), st.floats(0, 700, allow_nan=False))
COLOURS = ("red", "green", "yellow")


@st.composite
def scenes(draw: st.DrawFn) -> Any:
    """A scene that the schema admits, then :func:`mutate`-d."""
    objects = []
    for i in draw(st.lists(st.integers(1, 12), unique=True, max_size=7)):
        x1, y1 = draw(coord), draw(coord)
        cls = draw(st.sampled_from(ONTO.classes))
        obj: dict[str, Any] = {"id": i, "class": cls,
                               "bbox": [x1, y1, x1 + draw(st.integers(1, 80)), y1 + draw(st.integers(1, 80))]}
        if draw(st.booleans()):
            obj["score"] = draw(st.floats(0, 1))
        if cls == "fruit" and draw(st.integers(0, 3)):
            obj["attributes"] = [draw(st.sampled_from(COLOURS))]
        objects.append(obj)
    known = [o["id"] for o in objects]
    relations = []
    for _ in range(draw(st.integers(0, 8)) if len(known) > 1 else 0):
        s, o = draw(st.lists(st.sampled_from(known), min_size=2, max_size=2, unique=True))
        rel: dict[str, Any] = {"subject": s, "predicate": draw(st.sampled_from(ONTO.relations)), "object": o}
        if draw(st.booleans()):
            rel["score"] = draw(st.floats(0, 1))
        relations.append(rel)
    raw = {"scene_id": draw(st.from_regex(r"[a-z0-9][a-z0-9-]{0,12}", fullmatch=True)),
           "objects": objects, "relations": relations}
    return mutate(draw, raw)


@st.composite
def plans(draw: st.DrawFn) -> tuple[int, Any]:
    """(which FACT set, a plan): a plan of the right shape (ids in or out of the FACT set, tokens
    from the vocabulary), then :func:`mutate`-d; about half start from that set's valid plan."""
    which = draw(st.integers(0, 1))
    if draw(st.booleans()):
        return which, mutate(draw, copy.deepcopy(VALID_PLANS[which]))
    actions = []
    for _ in range(draw(st.integers(0, 4))):
        act: dict[str, Any] = {"primitive": draw(st.sampled_from(ONTO.primitives)),
                               "arm": draw(st.sampled_from(ONTO.arms)), "object_id": draw(ids)}
        if act["primitive"] == "push":
            act["displacement"] = draw(st.sampled_from([0.08, 0.01, 0.2, 0.5]))
        actions.append(act)
    raw: dict[str, Any] = {"task": draw(st.sampled_from(ONTO.tasks)), "target_id": draw(st.one_of(st.none(), ids)),
                           "cooperation": draw(st.booleans()), "actions": actions}
    if draw(st.booleans()):
        raw["evidence"] = {
            "attributes": [[draw(ids), draw(st.sampled_from(ONTO.attribute_tokens))]
                           for _ in range(draw(st.integers(0, 3)))],
            "relations": [[draw(ids), draw(st.sampled_from(ONTO.relations)), draw(ids)]
                          for _ in range(draw(st.integers(0, 3)))],
        }
    return which, mutate(draw, raw)


def through_text(value: Any, via_text: bool) -> Any:
    """The document as given in-process, or as a file would hold it, read back through the
    bounded JSON reader."""
    return jsonio.loads(json.dumps(value), "<fuzz>") if via_text else value


def cited(plan: Any) -> set[int]:
    ev = plan.get("evidence") or {}
    out = {a["object_id"] for a in plan["actions"]} | ({plan["target_id"]} if plan["target_id"] is not None else set())
    out |= {i for i, _ in ev.get("attributes", [])}
    return out | {i for i, _, j in ev.get("relations", [])} | {j for _, _, j in ev.get("relations", [])}


@pytest.fixture(scope="module")
def pipeline(verifier: Verifier, planner: RulePlanner, b: SimpleNamespace) -> SimpleNamespace:
    fig4 = json.loads((b.EXAMPLES / "fig4_leaf_occlusion.json").read_text(encoding="utf-8"))
    prune = json.loads((b.EXAMPLES / "prune_foliage.json").read_text(encoding="utf-8"))
    facts = tuple(build_facts(scene_from_json(s, "<fuzz>")) for s in (fig4, prune))
    return SimpleNamespace(verifier=verifier, planner=planner, facts=facts)


@SETTINGS
@given(doc=scenes(), via_text=st.booleans())
def test_fuzz_scenes(pipeline: SimpleNamespace, doc: Any, via_text: bool) -> None:
    COUNT["scene"] += 1
    try:
        facts = build_facts(scene_from_json(through_text(doc, via_text), "<fuzz>"))
    except AgrilogicError as exc:
        event(f"scene rejected: {type(exc).__name__}")
        assert "\n" not in exc.one_line()
        return
    event("scene admitted")
    input_ids = {o["id"] for o in doc["objects"]}
    assert set(facts.object_ids) <= input_ids
    assert len(facts.statements) == 1 + len(facts.atoms())  # '#program base.' + one statement per atom
    result = pipeline.planner.plan(facts)
    if result.accepted:
        event(f"planned {result.plan_json['task']}")
        assert cited(result.plan_json) <= set(facts.object_ids)


@SETTINGS
@given(case=plans(), via_text=st.booleans())
def test_fuzz_plans(pipeline: SimpleNamespace, case: tuple[int, Any], via_text: bool) -> None:
    COUNT["plan"] += 1
    which, doc = case
    facts: FactSet = pipeline.facts[which]
    try:
        result = pipeline.verifier.check(facts, through_text(doc, via_text))
    except AgrilogicError as exc:
        event(f"plan rejected: {type(exc).__name__}")
        assert "\n" not in exc.one_line()
        return
    event("valid" if result.valid else f"invalid: {result.violations[0].category}")
    if result.valid:
        assert cited(doc) <= set(facts.object_ids)


def test_fuzz_ran_at_least_2000_documents() -> None:
    if not COUNT["scene"] or not COUNT["plan"]:
        pytest.skip("the fuzz tests did not run in this session")
    assert COUNT["scene"] + COUNT["plan"] >= 2000, COUNT
