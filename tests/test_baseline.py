"""Algorithm 1 (the rule baseline, asp/baseline.lp) on hand-built scenes: every branch, every
tie-break, the trace over the whole target set (Eq. 31), the plan layout, and the #consts."""

from __future__ import annotations

from functools import cache
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from agrilogic.errors import SceneError
from agrilogic.facts import build_facts
from agrilogic.planners.rules import RulePlanner
from agrilogic.scene import load_scene
from agrilogic.solver.ruleset import RuleSet

ROOT = Path(__file__).resolve().parents[1]


@cache
def _planner(*consts: str) -> RulePlanner:
    return RulePlanner(RuleSet.load(consts=list(consts)))


def _run(
    b: SimpleNamespace,
    objects: list[dict[str, Any]],
    relations: list[dict[str, Any]] = (),  # type: ignore[assignment]
    consts: tuple[str, ...] = (),
) -> tuple[dict[str, Any], dict[str, Any], Any]:
    facts = b.facts_of(b.scene(objects, relations))
    result = _planner(*consts).plan(facts)
    assert result.plan is not None
    return result.to_json()["trace"], result.plan_json, result.verification


def _box(x: int, size: int) -> list[int]:
    return [x, 0, x + size, size]


def _actions(plan: dict[str, Any]) -> list[tuple[str, str, int]]:
    return [(a["primitive"], a["arm"], a["object_id"]) for a in plan["actions"]]


# ---------------------------------------------------------------------------
# Harvest
# ---------------------------------------------------------------------------
def test_harvest_prefers_fruit_without_rigid_occluder(b: SimpleNamespace) -> None:
    # fruit 1: one rigid occluder (stem 2); fruit 3: two flexible occluders (leaves 4, 5)
    trace, plan, check = _run(
        b,
        [b.fruit(1, "red", score=0.99), b.obj(2, "stem"), b.fruit(3, "red", score=0.5), b.leaf(4), b.leaf(5)],
        [b.rel(1, "occluded", 2), b.rel(3, "occluded", 4), b.rel(3, "occluded", 5)],
    )
    assert trace == {
        "task": "harvest",
        "targets": [1, 3],
        "rigid_occluders": [2],
        "flexible_occluders": [4, 5],
        "cooperation": True,
    }
    assert plan["task"] == "harvest" and plan["target_id"] == 3 and plan["cooperation"] is True
    assert _actions(plan) == [("push", "secondary", 4), ("push", "secondary", 5), ("approach", "primary", 3)]
    assert all(a["displacement"] == pytest.approx(0.08) for a in plan["actions"][:2])
    assert "displacement" not in plan["actions"][2]
    assert check.valid and check.violations == ()


def test_harvest_fewest_occluders(b: SimpleNamespace) -> None:
    trace, plan, _ = _run(
        b,
        [b.fruit(1, "red", score=0.9), b.leaf(2), b.leaf(3), b.fruit(4, "red", score=0.6), b.leaf(5)],
        [b.rel(1, "occluded", 2), b.rel(1, "occluded", 3), b.rel(4, "occluded", 5)],
    )
    assert plan["target_id"] == 4
    assert _actions(plan) == [("push", "secondary", 5), ("approach", "primary", 4)]
    assert trace["flexible_occluders"] == [2, 3, 5]


def test_harvest_highest_score(b: SimpleNamespace) -> None:
    _, plan, _ = _run(b, [b.fruit(1, "red", score=0.7), b.fruit(2, "red", score=0.9), b.fruit(3, "red", score=0.8)])
    assert plan["target_id"] == 2


def test_harvest_lowest_id_on_a_full_tie(b: SimpleNamespace) -> None:
    _, plan, _ = _run(b, [b.fruit(9, "red", score=0.8), b.fruit(4, "red", score=0.8), b.fruit(6, "red", score=0.8)])
    assert plan["target_id"] == 4


def test_harvest_rigid_only_needs_no_cooperation(b: SimpleNamespace) -> None:
    trace, plan, check = _run(b, [b.fruit(1, "red"), b.obj(2, "stem")], [b.rel(1, "occluded", 2)])
    assert trace == {
        "task": "harvest",
        "targets": [1],
        "rigid_occluders": [2],
        "flexible_occluders": [],
        "cooperation": False,
    }
    assert plan["target_id"] == 1 and plan["cooperation"] is False
    assert _actions(plan) == [("approach", "primary", 1)]
    assert check.valid
    assert {v.code for v in check.violations} == {"rigid_occluder"}  # a warning


def test_harvest_beats_prune_and_thin(b: SimpleNamespace) -> None:
    objs = [
        b.fruit(1, "red"),
        b.leaf(2),
        b.leaf(3),
        b.leaf(4),
        b.fruit(5, "green"),
        b.fruit(6, "green"),
        b.fruit(7, "green"),
    ]
    rels = [b.rel(5, "near", 6), b.rel(6, "near", 7)]
    trace, plan, _ = _run(b, objs, rels)
    assert trace["task"] == "harvest" and trace["targets"] == [1]
    assert plan["target_id"] == 1


def test_trace_is_over_the_whole_target_set(b: SimpleNamespace) -> None:
    """Eq. (31) is over V*: cooperation c = 1 even though the chosen target needs no push."""
    trace, plan, check = _run(
        b,
        [b.fruit(1, "red"), b.fruit(3, "red"), b.leaf(4), b.fruit(5, "red"), b.obj(6, "pedicel")],
        [b.rel(3, "occluded", 4), b.rel(5, "occluded", 6)],
    )
    assert trace == {
        "task": "harvest",
        "targets": [1, 3, 5],
        "rigid_occluders": [6],
        "flexible_occluders": [4],
        "cooperation": True,
    }
    assert plan["target_id"] == 1
    assert plan["cooperation"] is False and _actions(plan) == [("approach", "primary", 1)]
    assert check.valid and check.violations == ()


def test_fruit_occluded_by_fruit_is_rigid(b: SimpleNamespace) -> None:
    trace, plan, _ = _run(b, [b.fruit(1, "red"), b.fruit(2, "green")], [b.rel(1, "occluded", 2)])
    assert trace["rigid_occluders"] == [2] and trace["flexible_occluders"] == []
    assert plan["actions"] == [{"primitive": "approach", "arm": "primary", "object_id": 1}]


def test_occlusion_direction_matters(b: SimpleNamespace) -> None:
    # <2, occluded, 1>: the leaf is occluded BY the fruit; the fruit has no occluder
    trace, plan, _ = _run(b, [b.fruit(1, "red"), b.leaf(2)], [b.rel(2, "occluded", 1)])
    assert trace["flexible_occluders"] == [] and trace["cooperation"] is False
    assert _actions(plan) == [("approach", "primary", 1)]


def test_plan_evidence(b: SimpleNamespace) -> None:
    _, plan, _ = _run(b, [b.fruit(1, "red"), b.leaf(2), b.leaf(3)], [b.rel(1, "occluded", 3), b.rel(1, "occluded", 2)])
    assert plan["evidence"] == {
        "attributes": [[1, "ripe"], [2, "flexible"], [3, "flexible"]],
        "relations": [[1, "occluded", 2], [1, "occluded", 3]],
    }


def test_red_leaf_is_not_harvested(b: SimpleNamespace) -> None:
    """Eq. (16) is for fruit only: a red leaf is not ripe."""
    trace, plan, _ = _run(b, [b.obj(1, "leaf", attrs=["red"]), b.fruit(2, "green")])
    assert trace["task"] == "idle" and plan["target_id"] is None


def test_gated_out_ripe_fruit_is_not_harvested(b: SimpleNamespace) -> None:
    facts = b.facts_of(b.scene([b.fruit(1, "red", score=0.01), b.fruit(2, "green")]))
    trace, plan = _planner().decide(facts)
    assert trace.task == "idle"


# ---------------------------------------------------------------------------
# Prune
# ---------------------------------------------------------------------------
def test_prune_at_delta_leaf(b: SimpleNamespace) -> None:
    # leaf 3 occludes two fruits, leaf 2 one fruit, leaf 1 none (but the largest box)
    objs = [
        b.leaf(1, _box(0, 90)),
        b.leaf(2, _box(100, 20)),
        b.leaf(3, _box(200, 10)),
        b.fruit(4, "green"),
        b.fruit(5, "green"),
    ]
    rels = [b.rel(4, "occluded", 3), b.rel(5, "occluded", 3), b.rel(5, "occluded", 2)]
    trace, plan, check = _run(b, objs, rels)
    assert trace["task"] == "prune" and trace["targets"] == [1, 2, 3]
    # V* is the leaves: nothing occludes a leaf here
    assert trace["rigid_occluders"] == [] and trace["flexible_occluders"] == [] and trace["cooperation"] is False
    assert plan["task"] == "prune" and plan["target_id"] == 3
    assert _actions(plan) == [("approach", "primary", 3)]
    assert check.valid


def test_prune_largest_box_then_lowest_id(b: SimpleNamespace) -> None:
    objs = [b.leaf(1, _box(0, 10)), b.leaf(2, _box(100, 30)), b.leaf(3, _box(200, 20))]
    assert _run(b, objs)[1]["target_id"] == 2
    same = [b.leaf(8, _box(0, 10)), b.leaf(5, _box(100, 10)), b.leaf(7, _box(200, 10))]
    assert _run(b, same)[1]["target_id"] == 5


def test_prune_counts_occluded_fruits_not_leaves(b: SimpleNamespace) -> None:
    # leaf 1 occludes two leaves, leaf 2 occludes one fruit: leaf 2 wins
    objs = [b.leaf(1, _box(0, 50)), b.leaf(2, _box(100, 10)), b.leaf(3), b.leaf(4), b.fruit(5, "green")]
    rels = [b.rel(3, "occluded", 1), b.rel(4, "occluded", 1), b.rel(5, "occluded", 2)]
    trace, plan, _ = _run(b, objs, rels)
    assert plan["target_id"] == 2
    # over V* = the leaves, leaf 1 occludes leaves 3 and 4: V_flex = {1}
    assert trace["flexible_occluders"] == [1] and trace["cooperation"] is True


def test_prune_pushes_the_flexible_occluders_of_the_chosen_leaf(b: SimpleNamespace) -> None:
    objs = [b.leaf(1), b.leaf(2), b.leaf(3), b.obj(4, "stem"), b.fruit(5, "green")]
    rels = [b.rel(5, "occluded", 1), b.rel(1, "occluded", 2), b.rel(1, "occluded", 4)]
    trace, plan, check = _run(b, objs, rels)
    assert plan["target_id"] == 1
    assert _actions(plan) == [("push", "secondary", 2), ("approach", "primary", 1)]
    assert plan["cooperation"] is True
    assert trace["rigid_occluders"] == [4] and trace["flexible_occluders"] == [2]
    assert check.valid


def test_two_leaves_are_not_enough(b: SimpleNamespace) -> None:
    trace, plan, _ = _run(b, [b.leaf(1), b.leaf(2)])
    assert trace["task"] == "idle"


@pytest.mark.parametrize(("delta", "task"), [("2", "prune"), ("3", "idle"), ("1", "prune")])
def test_delta_leaf_override(b: SimpleNamespace, delta: str, task: str) -> None:
    trace, plan, check = _run(b, [b.leaf(1), b.leaf(2)], consts=(f"delta_leaf={delta}",))
    assert trace["task"] == task and plan["task"] == task
    assert check.valid


def test_delta_leaf_override_moves_prune_to_thin(b: SimpleNamespace) -> None:
    objs = [b.leaf(1), b.leaf(2), b.leaf(3), b.fruit(4, "green"), b.fruit(5, "green"), b.fruit(6, "green")]
    rels = [b.rel(4, "near", 5), b.rel(6, "near", 5)]
    assert _run(b, objs, rels)[0]["task"] == "prune"
    assert _run(b, objs, rels, consts=("delta_leaf=4",))[0]["task"] == "thin"


# ---------------------------------------------------------------------------
# Thin
# ---------------------------------------------------------------------------
def test_thin_cluster_through_near_in_either_direction(b: SimpleNamespace) -> None:
    objs = [
        b.fruit(1, "green", _box(0, 30)),
        b.fruit(2, "yellow", _box(100, 10)),
        b.fruit(3, "green", _box(200, 20)),
        b.leaf(4),
    ]
    rels = [b.rel(1, "near", 2), b.rel(3, "near", 2), b.rel(2, "occluded", 4)]
    trace, plan, check = _run(b, objs, rels)
    assert trace == {
        "task": "thin",
        "targets": [1, 2, 3],
        "rigid_occluders": [],
        "flexible_occluders": [4],
        "cooperation": True,
    }
    assert plan["task"] == "thin" and plan["target_id"] == 2  # smallest box
    assert _actions(plan) == [("push", "secondary", 4), ("approach", "primary", 2)]
    assert [2, "unripe"] in plan["evidence"]["attributes"]
    assert check.valid


def test_thin_needs_cluster_min_connected(b: SimpleNamespace) -> None:
    # three unripe fruits, but 3 is linked only through a leaf and an occluded relation
    objs = [b.fruit(1, "green"), b.fruit(2, "green"), b.fruit(3, "green"), b.leaf(4)]
    rels = [b.rel(1, "near", 2), b.rel(2, "near", 4), b.rel(4, "near", 3), b.rel(3, "occluded", 1)]
    trace, plan, _ = _run(b, objs, rels)
    assert trace["task"] == "idle" and trace["targets"] == []
    assert plan == {
        "task": "idle",
        "target_id": None,
        "cooperation": False,
        "actions": [],
        "evidence": {"attributes": [], "relations": []},
    }


def test_thin_largest_cluster_wins_over_smaller_box(b: SimpleNamespace) -> None:
    # cluster A = {1, 2, 3} (with the smallest box, 1), cluster B = {4, 5, 6, 7}
    objs = [
        b.fruit(1, "green", _box(0, 5)),
        b.fruit(2, "green", _box(10, 30)),
        b.fruit(3, "green", _box(50, 30)),
        b.fruit(4, "green", _box(100, 40)),
        b.fruit(5, "green", _box(200, 20)),
        b.fruit(6, "green", _box(300, 40)),
        b.fruit(7, "green", _box(400, 40)),
    ]
    rels = [b.rel(1, "near", 2), b.rel(2, "near", 3), b.rel(4, "near", 5), b.rel(6, "near", 5), b.rel(7, "near", 6)]
    trace, plan, _ = _run(b, objs, rels)
    assert trace["targets"] == [1, 2, 3, 4, 5, 6, 7]  # every fruit of every dense cluster
    assert plan["target_id"] == 5


def test_thin_equal_clusters_and_equal_boxes(b: SimpleNamespace) -> None:
    objs = [b.fruit(i, "green", _box(10 * i, 10)) for i in (3, 9, 4, 8, 2, 7)]
    rels = [b.rel(3, "near", 9), b.rel(9, "near", 4), b.rel(8, "near", 2), b.rel(7, "near", 8)]
    # clusters {3, 4, 9} and {2, 7, 8}: the one with the lowest id, then the lowest id in it
    assert _run(b, objs, rels)[1]["target_id"] == 2


def test_thin_stated_unripe_without_colour(b: SimpleNamespace) -> None:
    objs = [b.obj(i, "fruit", attrs=["unripe"]) for i in (1, 2, 3)]
    rels = [b.rel(1, "near", 2), b.rel(2, "near", 3)]
    assert _run(b, objs, rels)[0]["task"] == "thin"


@pytest.mark.parametrize(("cmin", "task"), [("2", "thin"), ("3", "idle"), ("4", "idle")])
def test_cluster_min_override(b: SimpleNamespace, cmin: str, task: str) -> None:
    trace, _, _ = _run(
        b, [b.fruit(1, "green"), b.fruit(2, "green")], [b.rel(2, "near", 1)], consts=(f"cluster_min={cmin}",)
    )
    assert trace["task"] == task


def test_cluster_min_override_on_bigger_cluster(b: SimpleNamespace) -> None:
    objs = [b.fruit(i, "green") for i in range(1, 5)]
    rels = [b.rel(1, "near", 2), b.rel(2, "near", 3), b.rel(3, "near", 4)]
    assert _run(b, objs, rels, consts=("cluster_min=4",))[0]["task"] == "thin"
    assert _run(b, objs, rels, consts=("cluster_min=5",))[0]["task"] == "idle"


# ---------------------------------------------------------------------------
# Idle
# ---------------------------------------------------------------------------
def test_idle_on_an_empty_scene(b: SimpleNamespace) -> None:
    trace, plan, check = _run(b, [])
    assert trace == {
        "task": "idle",
        "targets": [],
        "rigid_occluders": [],
        "flexible_occluders": [],
        "cooperation": False,
    }
    assert plan["target_id"] is None and plan["actions"] == [] and plan["cooperation"] is False
    assert check.valid and check.violations == ()


def test_idle_with_only_stems_and_unripe_singletons(b: SimpleNamespace) -> None:
    trace, _, _ = _run(
        b, [b.obj(1, "stem"), b.obj(2, "pedicel"), b.fruit(3, "green"), b.leaf(4)], [b.rel(3, "occluded", 4)]
    )
    assert trace["task"] == "idle"
    assert trace["flexible_occluders"] == []  # V* is empty, so are the occluder sets


# ---------------------------------------------------------------------------
# Constants and examples
# ---------------------------------------------------------------------------
def test_push_displacement_constant(b: SimpleNamespace) -> None:
    _, plan, check = _run(
        b, [b.fruit(1, "red"), b.leaf(2)], [b.rel(1, "occluded", 2)], consts=("push_displacement_mm=120",)
    )
    assert plan["actions"][0]["displacement"] == pytest.approx(0.12)
    assert check.valid


@pytest.mark.parametrize(
    ("example", "task", "target", "pushes"),
    [
        ("fig4_leaf_occlusion", "harvest", 1, [2]),
        ("harvest_rigid_stem", "harvest", 3, [4]),
        ("prune_foliage", "prune", 2, []),
        ("thin_cluster", "thin", 3, [5]),
        ("idle_nothing", "idle", None, []),
    ],
)
def test_examples(planner: RulePlanner, example: str, task: str, target: int | None, pushes: list[int]) -> None:
    result = planner.plan(build_facts(load_scene(ROOT / "examples" / f"{example}.json")))
    assert result.accepted
    plan = result.plan_json
    assert plan["task"] == task and plan["target_id"] == target
    assert [a["object_id"] for a in plan["actions"] if a["primitive"] == "push"] == pushes
    assert result.to_json()["trace"]["task"] == task


def test_result_json_shape(planner: RulePlanner) -> None:
    js = planner.plan(build_facts(load_scene(ROOT / "examples" / "fig4_leaf_occlusion.json"))).to_json()
    assert set(js) == {"planner", "plan", "verification", "trace"}
    assert js["planner"] == "rules"
    assert set(js["trace"]) == {"task", "targets", "rigid_occluders", "flexible_occluders", "cooperation"}
    assert set(js["verification"]) == {"valid", "hallucination", "violations"}
    assert set(js["plan"]) == {"task", "target_id", "cooperation", "actions", "evidence"}


def test_planner_is_deterministic(b: SimpleNamespace, planner: RulePlanner) -> None:
    objs = [b.fruit(i, "red", score=0.5) for i in (5, 3, 8)] + [b.leaf(1), b.leaf(2)]
    rels = [b.rel(5, "occluded", 1), b.rel(3, "occluded", 2), b.rel(8, "occluded", 1)]
    a = planner.plan(b.facts_of(b.scene(objs, rels))).to_json()
    z = planner.plan(b.facts_of(b.scene(objs[::-1], rels[::-1]))).to_json()
    assert a == z
    assert a["plan"]["target_id"] == 3


def test_planner_plan_respects_max_actions(b: SimpleNamespace, planner: RulePlanner) -> None:
    objs = [b.fruit(1, "red")] + [b.leaf(i) for i in range(2, 9)]
    rels = [b.rel(1, "occluded", i) for i in range(2, 9)]
    result = planner.plan(b.facts_of(b.scene(objs, rels)))
    assert result.plan is None or result.verification.valid


def test_prune_largest_box_with_huge_coordinates(b: SimpleNamespace, planner: RulePlanner) -> None:
    raw = b.scene([b.leaf(1, [0, 0, 65536, 65536]), b.leaf(2, _box(0, 10)), b.leaf(3, _box(0, 5))])
    try:
        facts = b.facts_of(raw)
    except SceneError:
        return  # refusing such a box at the boundary is fine too
    assert planner.decide(facts)[1].target_id == 1
