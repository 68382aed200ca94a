"""Property-based tests (hypothesis) with an INDEPENDENT Python oracle.

The oracle below re-states, from the issue's text, g(.) (gates + Eqs. 16-17), the verifier's
schema / fact / precondition / sequence rules, and Algorithm 1 with its tie-break. It shares no
code with agrilogic. Properties:

- the FACTs agree with the oracle's FACTs;
- the verifier never calls valid a plan that the oracle says breaks a rule, and the verdicts
  (codes, steps, valid, hallucination) agree exactly;
- the rule planner's plan on a random scene is what the oracle's Algorithm 1 gives, and valid.
"""

from __future__ import annotations

import copy
from typing import Any

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from agrilogic.facts import build_facts
from agrilogic.planners.rules import RulePlanner
from agrilogic.scene import scene_from_json
from agrilogic.verify import Verifier

# ---------------------------------------------------------------------------
# The vocabulary, as the issue states it
# ---------------------------------------------------------------------------
CLASSES = ["fruit", "leaf", "stem", "pedicel"]
RELATIONS = ["occluded", "attached_to", "near", "in_front_of"]  # ontology order (pair-gate ties)
ATTRIBUTES = ["ripe", "unripe", "rigid", "flexible", "red", "green", "yellow"]
TASKS = ["harvest", "prune", "thin", "idle"]
ACTING = {"harvest": ("fruit", "ripe"), "thin": ("fruit", "unripe"), "prune": ("leaf", None)}
ARM = {"approach": "primary", "push": "secondary"}
TAU_DET = 0.05
MAX_ACTIONS = 6  # CAS length bound (asp/domain.lp)
MIN_PUSH_MM, MAX_PUSH_MM = 10, 200
DELTA_LEAF, CLUSTER_MIN = 3, 3
FACT_CODES = {
    "unknown_target",
    "unknown_action_object",
    "evidence_unknown_object",
    "evidence_unknown_attribute",
    "evidence_attr_not_fact",
    "evidence_unknown_predicate",
    "evidence_rel_not_fact",
}
WARNINGS = {"rigid_occluder", "unpushed_flexible_occluder"}
UNKNOWN_ID = 50

SETTINGS = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


# ---------------------------------------------------------------------------
# Oracle: FACTs
# ---------------------------------------------------------------------------
class OFacts:
    def __init__(self, raw: dict[str, Any]) -> None:
        kept = {o["id"]: o for o in raw["objects"] if o.get("score", 1.0) >= TAU_DET}
        self.cls = {i: o["class"] for i, o in kept.items()}
        self.attrs: dict[int, set[str]] = {}
        self.score = {i: round(o.get("score", 1.0) * 1000) for i, o in kept.items()}
        self.area = {}
        for i, o in kept.items():
            x1, y1, x2, y2 = (round(v) for v in o["bbox"])
            self.area[i] = (x2 - x1) * (y2 - y1)
            a = set(o.get("attributes", []))
            a.add("flexible" if o["class"] == "leaf" else "rigid")
            if o["class"] == "fruit":
                if "red" in a:
                    a.add("ripe")
                if a & {"green", "yellow"}:
                    a.add("unripe")
            self.attrs[i] = a
        best: dict[tuple[int, int], tuple[tuple[float, int], str]] = {}
        for r in raw["relations"]:
            s, p, o = r["subject"], r["predicate"], r["object"]
            if s in kept and o in kept:
                key = (-r.get("score", 1.0), RELATIONS.index(p))
                if (s, o) not in best or key < best[(s, o)][0]:
                    best[(s, o)] = (key, p)
        self.rels = {(s, p, o) for (s, o), (_, p) in best.items()}

    def occluders(self, i: int) -> set[int]:
        return {j for (s, p, j) in self.rels if s == i and p == "occluded"}


# ---------------------------------------------------------------------------
# Oracle: the verifier
# ---------------------------------------------------------------------------
def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def oracle_schema_ok(plan: Any) -> bool:
    if not isinstance(plan, dict):
        return False
    if (
        not {"task", "target_id", "cooperation", "actions"}
        <= set(plan)
        <= {"task", "target_id", "cooperation", "actions", "evidence"}
    ):
        return False
    if plan["task"] not in TASKS or not (plan["target_id"] is None or _is_int(plan["target_id"])):
        return False
    if not isinstance(plan["cooperation"], bool) or not isinstance(plan["actions"], list):
        return False
    if len(plan["actions"]) > 16:
        return False
    for a in plan["actions"]:
        if not isinstance(a, dict) or not {"primitive", "arm", "object_id"} <= set(a) <= {
            "primitive",
            "arm",
            "object_id",
            "displacement",
        }:
            return False
        if a["primitive"] not in ARM or a["arm"] not in ("primary", "secondary") or not _is_int(a["object_id"]):
            return False
        if "displacement" in a:
            d = a["displacement"]
            if isinstance(d, bool) or not isinstance(d, int | float) or not 0 < d <= 1.0:
                return False
    ev = plan.get("evidence", {})
    if not isinstance(ev, dict) or not set(ev) <= {"attributes", "relations"}:
        return False
    for key, shape in (
        ("attributes", (_is_int, lambda t: isinstance(t, str))),
        ("relations", (_is_int, lambda t: isinstance(t, str), _is_int)),
    ):
        items = ev.get(key, [])
        if not isinstance(items, list) or len(items) > 32:
            return False
        for item in items:
            if not isinstance(item, list) or len(item) != len(shape):
                return False
            if not all(ok(x) for ok, x in zip(shape, item, strict=True)):
                return False
    return True


def oracle_verdict(f: OFacts, plan: dict[str, Any]) -> set[tuple[str, int | None]]:
    """(code, step) of every violation the issue's rules call for; step None = the whole plan."""
    out: set[tuple[str, int | None]] = set()
    task, target, coop = plan["task"], plan["target_id"], plan["cooperation"]
    acts = [
        (k, a["primitive"], a["arm"], a["object_id"], a.get("displacement"))
        for k, a in enumerate(plan["actions"], start=1)
    ]
    ev = plan.get("evidence", {})
    known = f.cls.__contains__
    # fact
    if target is not None and not known(target):
        out.add(("unknown_target", None))
    for k, _, _, i, _ in acts:
        if not known(i):
            out.add(("unknown_action_object", k))
    for i, a in ev.get("attributes", []):
        if not known(i):
            out.add(("evidence_unknown_object", None))
        if a not in ATTRIBUTES:
            out.add(("evidence_unknown_attribute", None))
        elif known(i) and a not in f.attrs[i]:
            out.add(("evidence_attr_not_fact", None))
    for i, r, j in ev.get("relations", []):
        if not known(i) or not known(j):
            out.add(("evidence_unknown_object", None))
        if r not in RELATIONS:
            out.add(("evidence_unknown_predicate", None))
        elif known(i) and known(j) and (i, r, j) not in f.rels:
            out.add(("evidence_rel_not_fact", None))
    # precondition
    if task in ACTING:
        want_cls, want_attr = ACTING[task]
        if target is None:
            out.add(("missing_target", None))
        elif known(target):
            if f.cls[target] != want_cls:
                out.add(("target_wrong_class", None))
            elif want_attr and want_attr not in f.attrs[target]:
                out.add(("target_missing_attribute", None))
    if task == "idle":
        if target is not None:
            out.add(("idle_with_target", None))
        for k, *_ in acts:
            out.add(("idle_with_actions", k))
    pushes = [(k, i, d) for k, p, _, i, d in acts if p == "push"]
    for k, j, d in pushes:
        if known(j) and "flexible" not in f.attrs[j]:
            out.add(("push_not_flexible", k))
        if target is not None and known(j) and j != target and j not in f.occluders(target):
            out.add(("push_not_occluder", k))
        if target is not None and j == target:
            out.add(("push_on_target", k))
        if d is not None and not MIN_PUSH_MM <= round(d * 1000) <= MAX_PUSH_MM:
            out.add(("push_displacement_range", k))
        if not coop:
            out.add(("push_without_coop", k))
    for k, p, _, i, _ in acts:
        if p == "approach" and target is not None and i != target:
            out.add(("approach_not_target", k))
    if coop and not pushes:
        out.add(("coop_without_push", None))
    if target is not None and known(target):
        for j in f.occluders(target):
            if "rigid" in f.attrs[j]:
                out.add(("rigid_occluder", None))
            if task in ACTING and "flexible" in f.attrs[j] and j not in {i for _, i, _ in pushes}:
                out.add(("unpushed_flexible_occluder", None))
    # sequence
    approaches = [k for k, p, *_ in acts if p == "approach"]
    if task in ACTING and not approaches:
        out.add(("missing_approach", None))
    for k in approaches[1:]:
        out.add(("multiple_approach", k))
    for k, _, _ in pushes:
        if approaches and approaches[0] < k:
            out.add(("push_after_approach", k))
    seen: set[int] = set()
    for k, j, _ in pushes:
        if j in seen:
            out.add(("repeated_push", k))
        seen.add(j)
    for k, p, arm, _, _ in acts:
        if arm != ARM[p]:
            out.add(("wrong_arm", k))
    if len(acts) > MAX_ACTIONS:
        out.add(("too_many_actions", None))
    return out


# ---------------------------------------------------------------------------
# Oracle: Algorithm 1 and the documented tie-break
# ---------------------------------------------------------------------------
def oracle_algorithm1(f: OFacts) -> tuple[dict[str, Any], int | None]:
    ripe = sorted(i for i, c in f.cls.items() if c == "fruit" and "ripe" in f.attrs[i])
    leaves = sorted(i for i, c in f.cls.items() if c == "leaf")
    unripe = sorted(i for i, c in f.cls.items() if c == "fruit" and "unripe" in f.attrs[i])
    # connected components of unripe fruit under near (either direction)
    adj: dict[int, set[int]] = {i: set() for i in unripe}
    for s, p, o in f.rels:
        if p == "near" and s in adj and o in adj:
            adj[s].add(o)
            adj[o].add(s)
    comps: list[set[int]] = []
    todo = set(unripe)
    while todo:
        stack, comp = [min(todo)], set()
        while stack:
            n = stack.pop()
            if n not in comp:
                comp.add(n)
                stack.extend(adj[n] - comp)
        todo -= comp
        comps.append(comp)
    dense = [c for c in comps if len(c) >= CLUSTER_MIN]
    if ripe:
        task, vstar = "harvest", ripe
    elif len(leaves) >= DELTA_LEAF:
        task, vstar = "prune", leaves
    elif dense:
        task, vstar = "thin", sorted(set().union(*dense))
    else:
        task, vstar = "idle", []
    occ = set().union(*(f.occluders(i) for i in vstar)) if vstar else set()
    rig = sorted(j for j in occ if "rigid" in f.attrs[j])
    flex = sorted(j for j in occ if "flexible" in f.attrs[j])
    trace = {
        "task": task,
        "targets": vstar,
        "rigid_occluders": rig,
        "flexible_occluders": flex,
        "cooperation": bool(flex),
    }
    chosen: int | None = None
    if task == "harvest":
        chosen = min(
            vstar,
            key=lambda i: (any("rigid" in f.attrs[j] for j in f.occluders(i)), len(f.occluders(i)), -f.score[i], i),
        )
    elif task == "prune":

        def fruits_hidden(leaf: int) -> int:
            return sum(1 for (s, p, o) in f.rels if p == "occluded" and o == leaf and f.cls[s] == "fruit")

        chosen = min(vstar, key=lambda i: (-fruits_hidden(i), -f.area[i], i))
    elif task == "thin":
        biggest = max(len(c) for c in dense)
        cluster = min((c for c in dense if len(c) == biggest), key=min)
        chosen = min(cluster, key=lambda i: (f.area[i], i))
    return trace, chosen


# ---------------------------------------------------------------------------
# Strategies
# ---------------------------------------------------------------------------
_ATTRS_FOR = {
    "fruit": [None, ["red"], ["green"], ["yellow"], ["ripe"], ["unripe"], ["red", "ripe"], ["green", "unripe"]],
    "leaf": [None, ["green"], ["yellow"]],
    "stem": [None, ["green"]],
    "pedicel": [None],
}
_SCORES = [0.01, 0.3, 0.5, 0.9, 1.0]


#: Scene flavours, so that every branch of Algorithm 1 is reached often:
#: (class weights, fruit attributes, predicate weights)
_FLAVOURS = {
    "any": (CLASSES, _ATTRS_FOR["fruit"], RELATIONS + ["occluded"] * 3),
    "unripe-cluster": (
        ["fruit"] * 4 + ["leaf", "stem"],
        [["green"], ["yellow"], ["unripe"], None],
        ["near"] * 4 + ["occluded"] * 2 + ["attached_to"],
    ),
    "occluded-ripe": (
        ["fruit", "fruit", "leaf", "leaf", "stem", "pedicel"],
        [["red"], ["ripe"], ["green"]],
        ["occluded"] * 4 + ["near", "attached_to"],
    ),
    "foliage": (
        ["leaf"] * 3 + ["fruit", "stem"],
        [["green"], ["unripe"], None],
        ["occluded"] * 3 + ["near", "in_front_of"],
    ),
}


@st.composite
def scenes(draw: Any, max_objects: int = 7, flavour: str | None = None) -> dict[str, Any]:
    flavour = flavour or draw(st.sampled_from(sorted(_FLAVOURS)))
    classes, fruit_attrs, predicates = _FLAVOURS[flavour]
    ids = draw(st.lists(st.integers(1, 12), min_size=0 if flavour == "any" else 2, max_size=max_objects, unique=True))
    objects = []
    for i in ids:
        cls = draw(st.sampled_from(classes))
        x, y = draw(st.integers(0, 200)), draw(st.integers(0, 200))
        w, h = draw(st.integers(1, 60)), draw(st.integers(1, 60))
        o: dict[str, Any] = {"id": i, "class": cls, "bbox": [x, y, x + w, y + h]}
        if draw(st.booleans()):
            o["score"] = draw(st.sampled_from(_SCORES))
        attrs = draw(st.sampled_from(fruit_attrs if cls == "fruit" else _ATTRS_FOR[cls]))
        if attrs is not None:
            o["attributes"] = attrs
        objects.append(o)
    relations = []
    if len(ids) >= 2:
        for _ in range(draw(st.integers(0, 12))):
            s, o2 = draw(st.sampled_from(ids)), draw(st.sampled_from(ids))
            if s == o2:
                continue
            r: dict[str, Any] = {"subject": s, "predicate": draw(st.sampled_from(predicates)), "object": o2}
            if draw(st.booleans()):
                r["score"] = draw(st.sampled_from(_SCORES))
            relations.append(r)
        if flavour == "unripe-cluster" and draw(st.booleans()):  # a near-chain, each link either way
            fruits = [o["id"] for o in objects if o["class"] == "fruit"]
            for a, z in zip(fruits, fruits[1:], strict=False):
                pair = (a, z) if draw(st.booleans()) else (z, a)
                relations.append({"subject": pair[0], "predicate": "near", "object": pair[1]})
    return {"scene_id": "prop", "objects": objects, "relations": relations}


def _action(draw: Any, ids: list[int]) -> dict[str, Any]:
    prim = draw(st.sampled_from(["push", "approach"]))
    right = ARM[prim]
    wrong = "primary" if right == "secondary" else "secondary"
    a: dict[str, Any] = {
        "primitive": prim,
        "arm": draw(st.sampled_from([right, right, right, wrong])),
        "object_id": draw(st.sampled_from(ids + [UNKNOWN_ID])),
    }
    d = draw(st.sampled_from([None, 0.08, 0.08, 0.005, 0.01, 0.2, 0.25, 1.0]))
    if d is not None:
        a["displacement"] = d
    return a


def _evidence(draw: Any, ids: list[int]) -> dict[str, Any]:
    pool = ids + [UNKNOWN_ID]
    attrs = [
        [draw(st.sampled_from(pool)), draw(st.sampled_from(ATTRIBUTES + ["shiny", "Very Ripe"]))]
        for _ in range(draw(st.integers(0, 3)))
    ]
    rels = [
        [draw(st.sampled_from(pool)), draw(st.sampled_from(RELATIONS + ["hides"])), draw(st.sampled_from(pool))]
        for _ in range(draw(st.integers(0, 3)))
    ]
    return {"attributes": attrs, "relations": rels}


def _schema_break(draw: Any, plan: dict[str, Any]) -> Any:
    kind = draw(st.integers(0, 11))
    p = copy.deepcopy(plan)
    if kind == 0:
        del p[draw(st.sampled_from(["task", "target_id", "cooperation", "actions"]))]
    elif kind == 1:
        p["confidence"] = 0.9
    elif kind == 2:
        p["task"] = draw(st.sampled_from(["pick", "Harvest", 3]))
    elif kind == 3:
        p["target_id"] = draw(st.sampled_from(["1", True, [1]]))
    elif kind == 4:
        p["cooperation"] = draw(st.sampled_from(["yes", 1, None]))
    elif kind == 5:
        p["actions"] = p["actions"] + [
            {"primitive": draw(st.sampled_from(["grasp", "cut"])), "arm": "primary", "object_id": 1}
        ]
    elif kind == 6:
        p["actions"] = p["actions"] + [{"primitive": "push", "arm": "left", "object_id": 1}]
    elif kind == 7:
        p["actions"] = p["actions"] + [
            {
                "primitive": "push",
                "arm": "secondary",
                "object_id": 1,
                "displacement": draw(st.sampled_from([0, -0.1, 1.5, "8cm"])),
            }
        ]
    elif kind == 8:
        p["evidence"] = {"attributes": [[1]], "relations": []}
    elif kind == 9:
        p["actions"] = [{"primitive": "approach", "arm": "primary", "object_id": 1}] * 17
    elif kind == 10:
        p["evidence"] = {"attributes": [], "relations": [], "objects": [1]}
    else:
        return draw(st.sampled_from([None, [], "harvest", 3]))
    return p


@st.composite
def plans(draw: Any, ids: list[int], base: dict[str, Any] | None = None) -> Any:
    """A random plan over the scene's ids; or, given ``base``, a few small edits of it."""
    pool = ids + [UNKNOWN_ID]
    if base is not None:
        p = copy.deepcopy(base)
        for _ in range(draw(st.integers(0, 2))):
            edit = draw(st.integers(0, 7))
            if edit == 0:
                p["target_id"] = draw(st.none() | st.sampled_from(pool))
            elif edit == 1:
                p["task"] = draw(st.sampled_from(TASKS))
            elif edit == 2:
                p["cooperation"] = not p["cooperation"]
            elif edit == 3 and p["actions"]:
                del p["actions"][draw(st.integers(0, len(p["actions"]) - 1))]
            elif edit == 4:
                p["actions"].insert(draw(st.integers(0, len(p["actions"]))), _action(draw, ids))
            elif edit == 5:
                p["actions"] = p["actions"][::-1]
            elif edit == 6:
                p["evidence"] = _evidence(draw, ids)
            else:
                p["actions"] = p["actions"] + p["actions"][:1]
    else:
        p = {
            "task": draw(st.sampled_from(TASKS)),
            "target_id": draw(st.none() | st.sampled_from(pool)),
            "cooperation": draw(st.booleans()),
            "actions": [_action(draw, ids) for _ in range(draw(st.integers(0, 8)))],
        }
        if draw(st.booleans()):
            p["evidence"] = _evidence(draw, ids)
    if draw(st.integers(0, 7)) == 0:
        return _schema_break(draw, p)
    return p


# ---------------------------------------------------------------------------
# Properties
# ---------------------------------------------------------------------------
@SETTINGS
@given(raw=scenes())
def test_facts_agree_with_the_oracle(raw: dict[str, Any]) -> None:
    facts = build_facts(scene_from_json(raw))
    f = OFacts(raw)
    assert {o.id: o.cls for o in facts.objects} == f.cls
    assert {o.id: set(o.attributes) for o in facts.objects} == f.attrs
    assert {(r.subject, r.predicate, r.object) for r in facts.relations} == f.rels
    assert {o.id: o.score_permille for o in facts.objects} == f.score


def _compare(verifier: Verifier, raw: dict[str, Any], plan: Any) -> None:
    facts = build_facts(scene_from_json(raw))
    result = verifier.check(facts, plan)
    event("schema-invalid" if result.plan is None else "valid" if result.valid else "invalid")
    if not oracle_schema_ok(plan):
        assert not result.valid, plan
        assert result.violations and {v.category for v in result.violations} == {"schema"}
        assert not result.hallucination
        return
    assert not any(v.category == "schema" for v in result.violations), [v.to_json() for v in result.violations]
    want = oracle_verdict(OFacts(raw), plan)
    got = {(v.code, v.step) for v in result.violations}
    want_valid = not any(code not in WARNINGS for code, _ in want)
    # the safety property first: never valid while the oracle sees a broken rule
    if not want_valid:
        assert not result.valid, (plan, want)
    assert got == want, {"plan": plan, "missing": want - got, "unexpected": got - want}
    assert result.valid == want_valid
    assert result.hallucination == any(code in FACT_CODES for code, _ in want)


@SETTINGS
@given(data=st.data(), raw=scenes())
def test_random_plans_against_the_oracle(verifier: Verifier, data: st.DataObject, raw: dict[str, Any]) -> None:
    ids = sorted(o["id"] for o in raw["objects"])
    plan = data.draw(plans(ids))
    _compare(verifier, raw, plan)


@SETTINGS
@given(data=st.data(), raw=scenes())
def test_edited_planner_plans_against_the_oracle(
    planner: RulePlanner, verifier: Verifier, data: st.DataObject, raw: dict[str, Any]
) -> None:
    """Small edits of a valid plan: the near-miss plans a language model produces."""
    ids = sorted(o["id"] for o in raw["objects"])
    base = planner.decide(build_facts(scene_from_json(raw)))[1].to_json()
    plan = data.draw(plans(ids, base))
    _compare(verifier, raw, plan)


@pytest.mark.parametrize("flavour", sorted(_FLAVOURS))
def test_rule_planner_is_algorithm1_and_valid(planner: RulePlanner, flavour: str) -> None:
    """At most 6 objects: at most 5 pushes + 1 approach, inside the CAS bound."""

    @settings(SETTINGS, max_examples=50)
    @given(raw=scenes(max_objects=6, flavour=flavour))
    def run(raw: dict[str, Any]) -> None:
        _planner_matches_oracle(planner, raw)

    run()


def _planner_matches_oracle(planner: RulePlanner, raw: dict[str, Any]) -> None:
    facts = build_facts(scene_from_json(raw))
    result = planner.plan(facts)
    f = OFacts(raw)
    trace, chosen = oracle_algorithm1(f)
    event(f"task {trace['task']}, cooperation {trace['cooperation']}")
    assert result.to_json()["trace"] == trace
    plan = result.plan_json
    assert plan["task"] == trace["task"]
    assert plan["target_id"] == chosen
    if chosen is not None:
        pushes = sorted(j for j in f.occluders(chosen) if "flexible" in f.attrs[j])
        assert plan["actions"] == [
            {"primitive": "push", "arm": "secondary", "object_id": j, "displacement": 0.08} for j in pushes
        ] + [{"primitive": "approach", "arm": "primary", "object_id": chosen}]
        assert plan["cooperation"] == bool(pushes)
    else:
        assert plan["actions"] == [] and plan["cooperation"] is False
    assert result.verification.valid, [v.to_json() for v in result.verification.violations]
    assert not result.verification.hallucination
    assert oracle_verdict(f, plan) <= {(c, None) for c in WARNINGS}


def test_oracle_self_check() -> None:
    """The oracle itself on the issue's Fig. 4 plan (so a broken oracle cannot pass silently)."""
    raw = {
        "objects": [
            {"id": 1, "class": "fruit", "bbox": [0, 0, 5, 5], "attributes": ["red"]},
            {"id": 2, "class": "leaf", "bbox": [0, 0, 9, 9]},
        ],
        "relations": [{"subject": 1, "predicate": "occluded", "object": 2}],
    }
    good = {
        "task": "harvest",
        "target_id": 1,
        "cooperation": True,
        "actions": [
            {"primitive": "push", "arm": "secondary", "object_id": 2, "displacement": 0.08},
            {"primitive": "approach", "arm": "primary", "object_id": 1},
        ],
        "evidence": {"attributes": [[1, "ripe"]], "relations": [[1, "occluded", 2]]},
    }
    f = OFacts(raw)
    assert oracle_schema_ok(good) and oracle_verdict(f, good) == set()
    bad = copy.deepcopy(good)
    bad["actions"].reverse()
    assert oracle_verdict(f, bad) == {("push_after_approach", 2)}
    assert oracle_algorithm1(f) == (
        {"task": "harvest", "targets": [1], "rigid_occluders": [], "flexible_occluders": [2], "cooperation": True},
        1,
    )
    with pytest.raises(AssertionError):
        assert oracle_schema_ok({**good, "extra": 1})
