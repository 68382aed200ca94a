"""An independent, hand-written oracle for the solver-backed features' tests.

Nothing here calls clingo or reads asp/: the validity checks, what the scene
warrants, the planner's preference vector (asp/planner.lp), the edit distance
of the nearest fix (asp/fix.lp) and the satisfaction of a plan's claims are
re-implemented in plain Python from the documentation of the rule files, so the
tests can compare the solver's answers against a brute-force search.

Under ``--import-mode=importlib`` test modules cannot ``import`` this file by
name; tests/conftest.py registers it as ``solver_oracle`` (``import solver_oracle as so``).

The brute force (:func:`decisions`) enumerates the FULL candidate space of a
small scene: task x target (or none) x cooperation x every action sequence
(primitive x arm x object, up to the scene size) - a depth-first walk that only
cuts a branch once its prefix already breaks a check that no extension can
repair (a wrong arm, a push after the approach, ...). With at most 4 objects a
valid plan has at most 4 actions (distinct pushes of the other objects, then
one approach), so the enumeration is complete. Every plan it calls valid is
also checked with the product's Verifier by the tests.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from agrilogic.facts import FactSet, build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.ontology import Ontology
from agrilogic.scene import scene_from_json

# ---------------------------------------------------------------------------
# The documented constants (asp/domain.lp, asp/agronomy.lp, asp/fix.lp)
# ---------------------------------------------------------------------------
MAX_ACTIONS = 6
MIN_PUSH_MM = 10
MAX_PUSH_MM = 200
DEFAULT_PUSH_M = 0.08
DELTA_LEAF = 3
SHEET_LEAF_MIN = 5  # agronomy.lp: heavy foliage (the rule sheet's pruning threshold)
CLUSTER_MIN = 3
W_TASK, W_TARGET, W_COOP, W_ACTION, W_MINOR = 16, 8, 4, 2, 1

TASKS = ("harvest", "prune", "thin", "idle")
ACTING = ("harvest", "prune", "thin")
TARGET_CLASS = {"harvest": "fruit", "thin": "fruit", "prune": "leaf"}
TARGET_ATTR = {"harvest": "ripe", "thin": "unripe"}
ARM_OF = {"approach": "primary", "push": "secondary"}
TASK_RANK = {"harvest": 0, "prune": 1, "thin": 2, "idle": 3}
#: planner.lp's priorities, highest first (the order of the cost vector)
LEVELS = (60, 50, 44, 43, 42, 41, 40, 30, 10, 0)

SETTINGS = settings(
    deadline=None, max_examples=60, derandomize=True, database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


# ---------------------------------------------------------------------------
# Scenes
# ---------------------------------------------------------------------------
def facts_of(raw: dict[str, Any]) -> FactSet:
    return build_facts(scene_from_json(raw, "<oracle>"), AdmissionConfig())


@dataclass(frozen=True)
class World:
    """The FACTs of one scene as plain Python sets."""

    cls: tuple[tuple[int, str], ...]
    attrs: frozenset[tuple[int, str]]
    rels: frozenset[tuple[int, str, int]]
    scores: tuple[tuple[int, int], ...]
    areas: tuple[tuple[int, int], ...] = ()  # box area [px^2] per id

    @staticmethod
    def of(facts: FactSet) -> World:
        return World(
            cls=tuple((o.id, o.cls) for o in facts.objects),
            attrs=frozenset((o.id, a) for o in facts.objects for a in o.attributes),
            rels=frozenset((r.subject, r.predicate, r.object) for r in facts.relations),
            scores=tuple((o.id, o.score_permille) for o in facts.objects),
            areas=tuple((o.id, (o.box_px[2] - o.box_px[0]) * (o.box_px[3] - o.box_px[1]))
                        for o in facts.objects),
        )

    def area(self, i: int) -> int:
        return dict(self.areas)[i]

    @property
    def ids(self) -> tuple[int, ...]:
        return tuple(i for i, _ in self.cls)

    def klass(self, i: int) -> str | None:
        return dict(self.cls).get(i)

    def score(self, i: int) -> int:
        return dict(self.scores)[i]

    def has(self, i: int, a: str) -> bool:
        return (i, a) in self.attrs

    def occluders(self, t: int) -> set[int]:
        return {j for (i, r, j) in self.rels if i == t and r == "occluded"}


_ONTO = Ontology.load()
ATTRIBUTE_TOKENS = frozenset(_ONTO.attribute_tokens)
RELATION_TOKENS = frozenset(_ONTO.relations)


# ---------------------------------------------------------------------------
# Agronomy (asp/agronomy.lp)
# ---------------------------------------------------------------------------
def _unripe(w: World) -> set[int]:
    return {i for i, c in w.cls if c == "fruit" and w.has(i, "unripe")}


def cluster_sizes(w: World) -> dict[int, int]:
    """Each unripe fruit's component size under near (either direction)."""
    unripe = _unripe(w)
    adj: dict[int, set[int]] = {i: set() for i in unripe}
    for i, r, j in w.rels:
        if r == "near" and i in unripe and j in unripe:
            adj[i].add(j)
            adj[j].add(i)
    out: dict[int, int] = {}
    for start in sorted(unripe):
        if start in out:
            continue
        comp, todo = set(), [start]
        while todo:
            x = todo.pop()
            if x not in comp:
                comp.add(x)
                todo.extend(adj[x] - comp)
        out.update({x: len(comp) for x in comp})
    return out


def in_dense(w: World) -> set[int]:
    """Unripe fruits in a connected component (near, either direction) of >= cluster_min."""
    unripe = _unripe(w)
    adj: dict[int, set[int]] = {i: set() for i in unripe}
    for i, r, j in w.rels:
        if r == "near" and i in unripe and j in unripe:
            adj[i].add(j)
            adj[j].add(i)
    out: set[int] = set()
    seen: set[int] = set()
    for start in sorted(unripe):
        if start in seen:
            continue
        comp, todo = set(), [start]
        while todo:
            x = todo.pop()
            if x in comp:
                continue
            comp.add(x)
            todo.extend(adj[x] - comp)
        seen |= comp
        if len(comp) >= CLUSTER_MIN:
            out |= comp
    return out


def warranted(w: World) -> set[str]:
    out = set()
    if any(c == "fruit" and w.has(i, "ripe") for i, c in w.cls):
        out.add("harvest")
    if sum(1 for _, c in w.cls if c == "leaf") >= DELTA_LEAF:
        out.add("prune")
    if in_dense(w):
        out.add("thin")
    return out


def task_allowed(w: World, task: str) -> bool:
    """planner.lp's exclusions: an acting task only when warranted, idle only when nothing is."""
    wt = warranted(w)
    return task in wt if task in ACTING else not wt


# ---------------------------------------------------------------------------
# Validity (asp/verify/*.lp, re-written by hand)
# ---------------------------------------------------------------------------
def _mm(a: dict[str, Any]) -> int | None:
    d = a.get("displacement")
    return None if d is None else int(round(d * 1000))


def errors(w: World, plan: dict[str, Any]) -> set[str]:
    """The error codes the verifier's rules derive for a schema-valid plan."""
    out: set[str] = set()
    task, t, coop, acts = plan["task"], plan["target_id"], plan["cooperation"], plan["actions"]
    ev = plan.get("evidence") or {}
    known = set(w.ids)
    if t is not None and t not in known:
        out.add("unknown_target")
    for a in acts:
        if a["object_id"] not in known:
            out.add("unknown_action_object")
    for i, a in ev.get("attributes", []):
        if i not in known:
            out.add("evidence_unknown_object")
        if a not in ATTRIBUTE_TOKENS:
            out.add("evidence_unknown_attribute")
        if i in known and a in ATTRIBUTE_TOKENS and (i, a) not in w.attrs:
            out.add("evidence_attr_not_fact")
    for i, r, j in ev.get("relations", []):
        if i not in known or j not in known:
            out.add("evidence_unknown_object")
        if r not in RELATION_TOKENS:
            out.add("evidence_unknown_predicate")
        if i in known and j in known and r in RELATION_TOKENS and (i, r, j) not in w.rels:
            out.add("evidence_rel_not_fact")
    if task in ACTING and t is None:
        out.add("missing_target")
    if task in ACTING and t is not None and t in known:
        if w.klass(t) != TARGET_CLASS[task]:
            out.add("target_wrong_class")
        elif task in TARGET_ATTR and not w.has(t, TARGET_ATTR[task]):
            out.add("target_missing_attribute")
    if task == "idle" and t is not None:
        out.add("idle_with_target")
    if task == "idle" and acts:
        out.add("idle_with_actions")
    occ = w.occluders(t) if t is not None else set()
    pushes = [(k, a) for k, a in enumerate(acts, 1) if a["primitive"] == "push"]
    approaches = [k for k, a in enumerate(acts, 1) if a["primitive"] == "approach"]
    for k, a in pushes:
        j = a["object_id"]
        if j in known and not w.has(j, "flexible"):
            out.add("push_not_flexible")
        if t is not None and j in known and j != t and j not in occ:
            out.add("push_not_occluder")
        if j == t:
            out.add("push_on_target")
        mm = _mm(a)
        if mm is not None and not MIN_PUSH_MM <= mm <= MAX_PUSH_MM:
            out.add("push_displacement_range")
        if any(k0 < k for k0 in approaches):
            out.add("push_after_approach")
        if any(a0["object_id"] == j for k0, a0 in pushes if k0 < k):
            out.add("repeated_push")
    for a in acts:
        if a["primitive"] == "approach" and t is not None and a["object_id"] != t:
            out.add("approach_not_target")
        if a["arm"] != ARM_OF[a["primitive"]]:
            out.add("wrong_arm")
    if len(approaches) > 1:
        out.add("multiple_approach")
    if task in ACTING and not approaches:
        out.add("missing_approach")
    if coop and not pushes:
        out.add("coop_without_push")
    if not coop and pushes:
        out.add("push_without_coop")
    if len(acts) > MAX_ACTIONS:
        out.add("too_many_actions")
    return out


def valid(w: World, plan: dict[str, Any]) -> bool:
    return not errors(w, plan)


def warnings(w: World, plan: dict[str, Any]) -> list[tuple[str, int]]:
    """(code, occluder) of each warning (rigid_occluder, unpushed_flexible_occluder)."""
    t = plan["target_id"]
    if t is None:
        return []
    pushed = {a["object_id"] for a in plan["actions"] if a["primitive"] == "push"}
    out = []
    for j in sorted(w.occluders(t)):
        if w.has(j, "rigid"):
            out.append(("rigid_occluder", j))
        if plan["task"] in ACTING and w.has(j, "flexible") and j not in pushed:
            out.append(("unpushed_flexible_occluder", j))
    return out


# ---------------------------------------------------------------------------
# Plans
# ---------------------------------------------------------------------------
def act(p: str, arm: str, i: int, displacement: float | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"primitive": p, "arm": arm, "object_id": i}
    if displacement is not None:
        out["displacement"] = displacement
    return out


def make_plan(
    task: str, target: int | None, coop: bool, actions: Sequence[dict[str, Any]],
    attrs: Iterable[Sequence[Any]] = (), rels: Iterable[Sequence[Any]] = (),
) -> dict[str, Any]:
    return {"task": task, "target_id": target, "cooperation": coop, "actions": [dict(a) for a in actions],
            "evidence": {"attributes": [list(a) for a in attrs], "relations": [list(r) for r in rels]}}


def key(plan: dict[str, Any]) -> tuple[Any, ...]:
    """The decision: task, target, cooperation and the action list (as the planner's decision_key)."""
    return (plan["task"], plan["target_id"], plan["cooperation"],
            tuple((a["primitive"], a["arm"], a["object_id"]) for a in plan["actions"]))


def supporting(w: World, plan: dict[str, Any]) -> tuple[list[list[Any]], list[list[Any]]]:
    """The evidence the plan's decision rests on (support/2 of verify/support.lp, attr/rel only)."""
    t, task = plan["target_id"], plan["task"]
    attrs: set[tuple[Any, ...]] = set()
    rels: set[tuple[Any, ...]] = set()
    if t is not None and task in TARGET_ATTR and w.has(t, TARGET_ATTR[task]):
        attrs.add((t, TARGET_ATTR[task]))
    for a in plan["actions"]:
        if a["primitive"] != "push":
            continue
        j = a["object_id"]
        if w.has(j, "flexible"):
            attrs.add((j, "flexible"))
        if t is not None and (t, "occluded", j) in w.rels:
            rels.add((t, "occluded", j))
    return [list(x) for x in sorted(attrs)], [list(x) for x in sorted(rels)]


def with_support(w: World, plan: dict[str, Any]) -> dict[str, Any]:
    attrs, rels = supporting(w, plan)
    return {**plan, "evidence": {"attributes": attrs, "relations": rels}}


def _step_breaks(w: World, task: str, t: int | None, coop: bool,
                 prefix: Sequence[dict[str, Any]], a: dict[str, Any]) -> bool:
    """True when appending ``a`` breaks a check that no longer sequence can repair."""
    i, p = a["object_id"], a["primitive"]
    if i not in w.ids or a["arm"] != ARM_OF[p] or task == "idle":
        return True
    has_approach = any(x["primitive"] == "approach" for x in prefix)
    if p == "approach":
        return has_approach or (t is not None and i != t)
    return (not coop or has_approach or i == t or not w.has(i, "flexible")
            or (t is not None and i not in w.occluders(t))
            or any(x["primitive"] == "push" and x["object_id"] == i for x in prefix))


@lru_cache(maxsize=256)
def decisions(w: World, max_len: int | None = None) -> tuple[dict[str, Any], ...]:
    """Every valid decision (no evidence, default push displacement), by exhaustive search."""
    n = len(w.ids) if max_len is None else max_len
    alphabet = [act(p, arm, i, DEFAULT_PUSH_M if p == "push" else None)
                for p in ("approach", "push") for arm in ("primary", "secondary") for i in w.ids]
    out: list[dict[str, Any]] = []
    for task in TASKS:
        for t in (None, *w.ids):
            for coop in (False, True):
                stack: list[list[dict[str, Any]]] = [[]]
                while stack:
                    seq = stack.pop()
                    cand = make_plan(task, t, coop, seq)
                    if valid(w, cand):
                        out.append(cand)
                    if len(seq) < n:
                        stack.extend(seq + [a] for a in alphabet if not _step_breaks(w, task, t, coop, seq, a))
    out.sort(key=lambda p: repr(key(p)))
    return tuple(out)


def planner_space(w: World) -> list[dict[str, Any]]:
    """The decisions the asp planner may return: valid, allowed task, supporting evidence."""
    return [with_support(w, d) for d in decisions(w) if task_allowed(w, d["task"])]


def occludes_fruits(w: World, i: int) -> int:
    return sum(1 for f, c in w.cls if c == "fruit" and (f, "occluded", i) in w.rels)


def planner_cost(w: World, plan: dict[str, Any]) -> tuple[int, ...]:
    """planner.lp's cost vector, highest priority first (60, 50, 44, 43, 42, 41, 40, 30, 10, 0)."""
    task, t = plan["task"], plan["target_id"]
    pushes = [(k, a["object_id"]) for k, a in enumerate(plan["actions"], 1) if a["primitive"] == "push"]
    thin_loose = int(task == "thin" and t is not None and t not in in_dense(w))
    sizes, dense = cluster_sizes(w), in_dense(w)
    biggest = max((sizes[i] for i in dense), default=None)
    thin_small_cluster = (biggest - sizes[t] if task == "thin" and t in sizes and biggest is not None
                          else 0)
    thin_area = w.area(t) if task == "thin" and t in dense else 0
    is_leaf = task == "prune" and t is not None and w.klass(t) == "leaf"
    prune_gain = -occludes_fruits(w, t) if is_leaf else 0
    prune_area = -w.area(t) if task == "prune" and t is not None else 0
    conf = 1000 - w.score(t) if t is not None else 0
    tie = (t if t is not None else 0) + sum(-k * j for k, j in pushes)
    heavy = sum(1 for _, c in w.cls if c == "leaf") >= SHEET_LEAF_MIN
    rank = dict(TASK_RANK, **({} if heavy else {"prune": 2, "thin": 1}))
    return (rank[task], thin_loose, thin_small_cluster, thin_area, prune_gain, prune_area,
            len(warnings(w, plan)), len(pushes), conf, tie)


# ---------------------------------------------------------------------------
# Nearest fix: fix.lp's weighted edit, written independently
# ---------------------------------------------------------------------------
def _ev_items(plan: dict[str, Any]) -> set[tuple[Any, ...]]:
    ev = plan.get("evidence") or {}
    return ({("a", *x) for x in ev.get("attributes", [])}
            | {("r", *x) for x in ev.get("relations", [])})


def distance(orig: dict[str, Any], new: dict[str, Any]) -> int:
    """Task 16, target 8, cooperation 4, each differing action position 2, each displacement /
    evidence item 1 (fix.lp); a displacement counts where the original states one and the new
    plan pushes at that position with a different one."""
    d = 0
    d += W_TASK * (orig["task"] != new["task"])
    d += W_TARGET * (orig["target_id"] != new["target_id"])
    d += W_COOP * (orig["cooperation"] != new["cooperation"])
    a_old, a_new = orig["actions"], new["actions"]
    for k in range(max(len(a_old), len(a_new))):
        x = a_old[k] if k < len(a_old) else None
        y = a_new[k] if k < len(a_new) else None
        kx = None if x is None else (x["primitive"], x["arm"], x["object_id"])
        ky = None if y is None else (y["primitive"], y["arm"], y["object_id"])
        if kx != ky:
            d += W_ACTION
        if x is not None and y is not None and _mm(x) is not None and y["primitive"] == "push":
            new_mm = _mm(y) if _mm(y) is not None else round(DEFAULT_PUSH_M * 1000)
            d += W_MINOR * (new_mm != _mm(x))
    d += W_MINOR * len(_ev_items(orig) ^ _ev_items(new))
    return d


def fact_evidence(w: World, plan: dict[str, Any]) -> tuple[list[list[Any]], list[list[Any]]]:
    """The original's evidence items that are FACTs (keeping them costs nothing)."""
    ev = plan.get("evidence") or {}
    attrs = [list(x) for x in ev.get("attributes", []) if (x[0], x[1]) in w.attrs]
    rels = [list(x) for x in ev.get("relations", []) if (x[0], x[1], x[2]) in w.rels]
    return attrs, rels


def nearest_candidates(w: World, orig: dict[str, Any]) -> list[dict[str, Any]]:
    """For each valid decision, the closest valid plan to ``orig`` that makes it: the original's
    FACT evidence kept, the original's in-range displacement kept at the same position."""
    attrs, rels = fact_evidence(w, orig)
    out = []
    for d in decisions(w):
        acts = []
        for k, a in enumerate(d["actions"]):
            a = dict(a)
            if a["primitive"] == "push" and k < len(orig["actions"]):
                mm = _mm(orig["actions"][k])
                if mm is not None and MIN_PUSH_MM <= mm <= MAX_PUSH_MM:
                    a["displacement"] = orig["actions"][k]["displacement"]
            acts.append(a)
        out.append({**d, "actions": acts, "evidence": {"attributes": attrs, "relations": rels}})
    return out


# ---------------------------------------------------------------------------
# Claims (diagnose.claims_of atoms) and their satisfaction by a plan
# ---------------------------------------------------------------------------
def claim_of_atom(sym: Any) -> tuple[Any, ...]:
    """A clingo symbol of a Claim as a plain tuple."""
    args = []
    for a in sym.arguments:
        args.append(a.number if a.type.name == "Number" else (a.string if a.type.name == "String" else str(a)))
    return (sym.name, *args)


def satisfied(w: World, decision: dict[str, Any], claims: Iterable[tuple[Any, ...]]) -> dict[str, Any] | None:
    """A plan that makes ``decision`` and every claim, if the claims allow it (else None).

    Evidence claims hold when they are FACTs; a displacement claim on step K holds unless
    step K is a push with an out-of-range displacement (it rides on the action at K, if any).
    """
    acts = [dict(a) for a in decision["actions"]]
    attrs: list[list[Any]] = []
    rels: list[list[Any]] = []
    for c in claims:
        name = c[0]
        if name == "cand_task" and decision["task"] != c[1]:
            return None
        if name == "cand_no_target" and decision["target_id"] is not None:
            return None
        if name == "cand_target" and decision["target_id"] != c[1]:
            return None
        if name == "cand_coop" and int(decision["cooperation"]) != c[1]:
            return None
        if name == "cand_action":
            k = c[1]
            if not 1 <= k <= len(acts):
                return None
            a = acts[k - 1]
            if (a["primitive"], a["arm"], a["object_id"]) != c[2:]:
                return None
        if name == "cand_displacement":
            k, mm = c[1], c[2]
            if k > MAX_ACTIONS:
                return None
            if k <= len(acts):
                if acts[k - 1]["primitive"] == "push" and not MIN_PUSH_MM <= mm <= MAX_PUSH_MM:
                    return None
                acts[k - 1]["displacement"] = mm / 1000
        if name == "cand_evidence_attr":
            if (c[1], c[2]) not in w.attrs:
                return None
            attrs.append([c[1], c[2]])
        if name == "cand_evidence_rel":
            if (c[1], c[2], c[3]) not in w.rels:
                return None
            rels.append([c[1], c[2], c[3]])
    return {**decision, "actions": acts, "evidence": {"attributes": attrs, "relations": rels}}


def witness(w: World, claims: Sequence[tuple[Any, ...]]) -> dict[str, Any] | None:
    """A valid plan that makes all the claims, found by brute force (None: there is none)."""
    for d in decisions(w):
        p = satisfied(w, d, claims)
        if p is not None:
            return p
    return None


# ---------------------------------------------------------------------------
# Strategies
# ---------------------------------------------------------------------------
CLASSES = ("fruit", "fruit", "leaf", "leaf", "stem", "pedicel")
COLOURS = ("red", "green", "yellow", None)
PREDICATES = ("occluded", "occluded", "near", "near", "attached_to", "in_front_of")


@st.composite
def scenes(draw: Any, max_objects: int = 4, ripe: int = 0) -> dict[str, Any]:
    """Random scenes of 1..max_objects objects (the first ``ripe`` of them red fruits)."""
    n = draw(st.integers(max(1, ripe), max_objects))
    objects = []
    for i in range(1, n + 1):
        cls = "fruit" if i <= ripe else draw(st.sampled_from(CLASSES))
        o: dict[str, Any] = {"id": i, "class": cls, "bbox": [10 * i, 10, 10 * i + 30, 40],
                             "score": draw(st.integers(30, 99)) / 100}
        if cls == "fruit":
            colour = "red" if i <= ripe else draw(st.sampled_from(COLOURS))
            if colour:
                o["attributes"] = [colour]
        objects.append(o)
    relations = []
    for i, j in itertools.permutations(range(1, n + 1), 2):
        if draw(st.integers(0, 2)) == 0:
            continue
        relations.append({"subject": i, "predicate": draw(st.sampled_from(PREDICATES)), "object": j,
                          "score": draw(st.integers(10, 99)) / 100})
    return {"scene_id": "oracle", "objects": objects, "relations": relations}


def random_actions(draw: Any, ids: Sequence[int], max_len: int = 4) -> list[dict[str, Any]]:
    n = draw(st.integers(0, max_len))
    out = []
    for _ in range(n):
        p = draw(st.sampled_from(("approach", "push", "push")))
        arm = draw(st.sampled_from((ARM_OF[p], ARM_OF[p], ARM_OF[p], "primary", "secondary")))
        i = draw(st.sampled_from((*ids, *ids, 9)))
        disp = None
        if p == "push":
            disp = draw(st.sampled_from((0.08, 0.08, None, 0.05, 0.5, 0.005)))
        out.append(act(p, arm, i, disp))
    return out


def random_plan(draw: Any, w: World) -> dict[str, Any]:
    """Any schema-valid plan over the scene's ids (plus the unknown id 9), mostly near-valid."""
    ids = w.ids
    task = draw(st.sampled_from(TASKS))
    target = draw(st.sampled_from((None, *ids, *ids, 9)))
    coop = draw(st.booleans())
    actions = random_actions(draw, ids)
    fact_attrs = sorted(w.attrs)
    fact_rels = sorted(w.rels)
    attrs = draw(st.lists(st.sampled_from(fact_attrs), max_size=2, unique=True)) if fact_attrs else []
    rels = draw(st.lists(st.sampled_from(fact_rels), max_size=2, unique=True)) if fact_rels else []
    if draw(st.integers(0, 3)) == 0:
        attrs.append(draw(st.sampled_from([(ids[0], "flexible"), (ids[0], "ripe"), (9, "ripe")])))
    if draw(st.integers(0, 3)) == 0:
        rels.append(draw(st.sampled_from([(ids[0], "occluded", 9), (9, "near", ids[0])]
                                         + [(i, "occluded", j) for i in ids for j in ids if i != j])))
    attrs = list(dict.fromkeys(tuple(a) for a in attrs))
    rels = list(dict.fromkeys(tuple(r) for r in rels))
    return make_plan(task, target, coop, actions, attrs, rels)


MUTATIONS = ("task", "target", "coop", "arm", "drop", "push", "swap", "displacement", "bad_evidence",
             "good_evidence", "unknown")


def mutate(draw: Any, w: World, plan: dict[str, Any]) -> dict[str, Any]:
    """One small edit of a plan (it may or may not stay valid)."""
    p = make_plan(plan["task"], plan["target_id"], plan["cooperation"], plan["actions"],
                  plan["evidence"]["attributes"], plan["evidence"]["relations"])
    ids = w.ids
    kind = draw(st.sampled_from(MUTATIONS))
    acts = p["actions"]
    if kind == "task":
        p["task"] = draw(st.sampled_from([t for t in TASKS if t != p["task"]]))
    elif kind == "target":
        p["target_id"] = draw(st.sampled_from([x for x in (None, *ids) if x != p["target_id"]]))
    elif kind == "coop":
        p["cooperation"] = not p["cooperation"]
    elif kind == "arm" and acts:
        a = acts[draw(st.integers(0, len(acts) - 1))]
        a["arm"] = "secondary" if a["arm"] == "primary" else "primary"
    elif kind == "drop" and acts:
        del acts[draw(st.integers(0, len(acts) - 1))]
    elif kind == "push":
        acts.insert(draw(st.integers(0, len(acts))), act("push", "secondary", draw(st.sampled_from(ids)), 0.08))
    elif kind == "swap" and len(acts) >= 2:
        k = draw(st.integers(0, len(acts) - 2))
        acts[k], acts[k + 1] = acts[k + 1], acts[k]
    elif kind == "displacement" and any(a["primitive"] == "push" for a in acts):
        a = next(a for a in acts if a["primitive"] == "push")
        a["displacement"] = draw(st.sampled_from((0.005, 0.5, 0.12)))
    elif kind == "bad_evidence":
        p["evidence"]["attributes"].append([ids[-1], draw(st.sampled_from(("ripe", "flexible", "rigid")))])
    elif kind == "good_evidence" and w.rels:
        r = draw(st.sampled_from(sorted(w.rels)))
        if list(r) not in p["evidence"]["relations"]:
            p["evidence"]["relations"].append(list(r))
    elif kind == "unknown":
        if acts:
            acts[draw(st.integers(0, len(acts) - 1))]["object_id"] = 9
        else:
            p["target_id"] = 9
    for part in ("attributes", "relations"):
        p["evidence"][part] = [list(x) for x in dict.fromkeys(tuple(x) for x in p["evidence"][part])]
    return p


def near_plan(draw: Any, w: World) -> dict[str, Any]:
    """A valid decision (with its supporting evidence) edited 0-2 times, or a random plan."""
    ds = decisions(w)
    if not ds or draw(st.integers(0, 4)) == 0:
        return random_plan(draw, w)
    p = with_support(w, draw(st.sampled_from(ds)))
    for _ in range(draw(st.integers(0, 2))):
        p = mutate(draw, w, p)
    return p


def decisions_exhaustive(w: World, max_len: int) -> list[dict[str, Any]]:
    """The same search as :func:`decisions` without any pruning: the full product, filtered."""
    alphabet = [act(p, arm, i, DEFAULT_PUSH_M if p == "push" else None)
                for p in ("approach", "push") for arm in ("primary", "secondary") for i in w.ids]
    out = []
    for task, t, coop in itertools.product(TASKS, (None, *w.ids), (False, True)):
        for n in range(max_len + 1):
            for seq in itertools.product(alphabet, repeat=n):
                cand = make_plan(task, t, coop, seq)
                if valid(w, cand):
                    out.append(cand)
    out.sort(key=lambda p: repr(key(p)))
    return out


def with_displacements(plan: dict[str, Any]) -> dict[str, Any]:
    """The plan with the default displacement written on every push that states none."""
    acts = [dict(a) if a["primitive"] != "push" or "displacement" in a else {**a, "displacement": DEFAULT_PUSH_M}
            for a in plan["actions"]]
    return {**plan, "actions": acts}


def load_json(path: Any) -> Any:
    with open(path, encoding="utf-8") as fh:
        return json.load(fh)


def edited_plan(draw: Any, w: World) -> dict[str, Any]:
    """A valid decision (with its supporting evidence) edited 1-3 times: mostly invalid, near-valid."""
    ds = decisions(w)
    p = with_support(w, draw(st.sampled_from(ds)))
    for _ in range(draw(st.integers(1, 3))):
        p = mutate(draw, w, p)
    return p
