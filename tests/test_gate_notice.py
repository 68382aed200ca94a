"""agrilogic/gate_notice.py: the relations the admission gates dropped that the chosen decision's
rules read (the verifier's own answer on the restored FACTs), and the one line ``plan`` prints
(the whole command: tests/cli/test_plan_commands.py)."""

from __future__ import annotations

from types import SimpleNamespace

from agrilogic.facts import build_facts
from agrilogic.gate_notice import DroppedRead, dropped_reads, notice_line
from agrilogic.gates import AdmissionConfig
from agrilogic.plan import Plan
from agrilogic.scene import scene_from_json
from agrilogic.verify import Verifier


def _crowded(b: SimpleNamespace) -> dict:
    """101 stems occluded by a leaf sort before the decisive rel(900, occluded, 901) among equal
    scores, so K_rel = 100 cuts it."""
    objs = [b.obj(i, "stem") for i in range(10, 111)] + [b.leaf(200), b.fruit(900, "red"), b.leaf(901)]
    rels = [b.rel(i, "occluded", 200) for i in range(10, 111)] + [b.rel(900, "occluded", 901)]
    return b.scene(objs, rels, "crowded")


def test_a_pushed_occluder_is_read_through_the_plans_support(b: SimpleNamespace) -> None:
    scene = scene_from_json(_crowded(b))
    facts = build_facts(scene, AdmissionConfig(k_rel=100))
    plan = Plan.from_json(b.plan("harvest", 900, True, [b.push(901), b.approach(900)]))
    reads = dropped_reads(Verifier(), scene, facts, plan)
    assert [(r.atom, r.reason, r.cites) for r in reads] == [("rel(900,occluded,901)", "over_k_rel", ("support",))]
    assert dropped_reads(Verifier(), scene, facts, None) == ()


def test_an_unpushed_occluder_is_read_through_the_warning_and_the_others_are_not(b: SimpleNamespace) -> None:
    scene = scene_from_json(_crowded(b))
    facts = build_facts(scene, AdmissionConfig(k_rel=100))
    plan = Plan.from_json(b.plan("harvest", 900, False, [b.approach(900)]))
    reads = dropped_reads(Verifier(), scene, facts, plan)
    # the one stem relation cut with it (rel(110,occluded,200)) is read by no rule of this decision
    assert [(r.atom, r.cites) for r in reads] == [("rel(900,occluded,901)", ("warning unpushed_flexible_occluder",))]
    assert dropped_reads(Verifier(), scene, build_facts(scene, AdmissionConfig(k_rel=1000)), plan) == ()


def test_the_notice_line_says_what_was_dropped_and_how_to_keep_it() -> None:
    read = DroppedRead("rel(900,occluded,901)", "over_k_rel", ("support",))
    assert notice_line((read,), 100, 102) == (
        "gates: dropped rel(900,occluded,901) (over_k_rel: support), which this decision's rules read; "
        "--k-rel 102 keeps every relation")
    pair = DroppedRead("rel(1,near,2)", "pair_duplicate", ("support", "error push_not_occluder"))
    assert notice_line((pair,), 100, 50) == (
        "gates: dropped rel(1,near,2) (pair_duplicate: support, error push_not_occluder), "
        "which this decision's rules read")
    assert notice_line((), 100, 102) is None
    assert read.to_json() == {"relation": "rel(900,occluded,901)", "reason": "over_k_rel", "cited_by": ["support"]}
