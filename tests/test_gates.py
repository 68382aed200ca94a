"""Admission gates (Section 3.2.5): tau_det on nodes, one predicate per ordered pair, top K_rel."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from agrilogic.errors import InputError
from agrilogic.gates import AdmissionConfig, admit
from agrilogic.ontology import Ontology
from agrilogic.scene import scene_from_json

ORDER = Ontology.load().relations


def _admit(raw: dict, **cfg: float) -> object:
    return admit(scene_from_json(raw), AdmissionConfig(**cfg), ORDER)  # type: ignore[arg-type]


def _triplets(report: object) -> list[tuple[int, str, int]]:
    return [(r.subject, r.predicate, r.object) for r in report.scene.relations]  # type: ignore[attr-defined]


def _dropped(report: object) -> set[tuple[str, tuple, str]]:
    return {(d.kind, tuple(d.item), d.reason) for d in report.dropped}  # type: ignore[attr-defined]


def test_defaults_are_the_papers() -> None:
    assert AdmissionConfig().tau_det == 0.05
    assert AdmissionConfig().k_rel == 100


def test_tau_det_drops_objects_and_their_relations(b: SimpleNamespace) -> None:
    raw = b.scene(
        [
            b.fruit(1, "red", score=0.9),
            b.leaf(2, score=0.04),
            b.leaf(3, score=0.05),
            b.obj(4, "stem", score=0.3),
        ],
        [
            b.rel(1, "occluded", 2, 0.9),
            b.rel(2, "near", 3, 0.9),
            b.rel(1, "occluded", 3, 0.5),
            b.rel(4, "near", 1),
        ],
    )
    report = _admit(raw)
    assert [o.id for o in report.scene.objects] == [1, 3, 4]  # 0.05 itself is admitted (>=)
    assert _triplets(report) == [(1, "occluded", 3), (4, "near", 1)]
    assert _dropped(report) == {
        ("object", (2,), "below_tau_det"),
        ("relation", (1, "occluded", 2), "dangling"),
        ("relation", (2, "near", 3), "dangling"),
    }


def test_tau_det_is_configurable(b: SimpleNamespace) -> None:
    raw = b.scene([b.fruit(1, "red", score=0.9), b.leaf(2, score=0.4)], [b.rel(1, "occluded", 2)])
    assert [o.id for o in _admit(raw, tau_det=0.5).scene.objects] == [1]
    assert [o.id for o in _admit(raw, tau_det=0.4).scene.objects] == [1, 2]
    assert _admit(raw, tau_det=0.0).dropped == ()


def test_one_predicate_per_ordered_pair_highest_score(b: SimpleNamespace) -> None:
    raw = b.scene(
        [b.fruit(1, "red"), b.leaf(2)],
        [
            b.rel(1, "occluded", 2, 0.6),
            b.rel(1, "near", 2, 0.8),
            b.rel(1, "in_front_of", 2, 0.7),
            # the reverse pair is a different ordered pair and keeps its own best predicate
            b.rel(2, "in_front_of", 1, 0.3),
            b.rel(2, "near", 1, 0.2),
        ],
    )
    report = _admit(raw)
    assert _triplets(report) == [(1, "near", 2), (2, "in_front_of", 1)]
    assert _dropped(report) == {
        ("relation", (1, "occluded", 2), "pair_duplicate"),
        ("relation", (1, "in_front_of", 2), "pair_duplicate"),
        ("relation", (2, "near", 1), "pair_duplicate"),
    }


def test_pair_tie_goes_to_the_ontology_order(b: SimpleNamespace) -> None:
    rels = [b.rel(1, "near", 2, 0.5), b.rel(1, "occluded", 2, 0.5)]
    for order in (rels, rels[::-1]):
        report = _admit(b.scene([b.fruit(1, "red"), b.leaf(2)], order))
        assert _triplets(report) == [(1, "occluded", 2)]


def test_k_rel_ranks_by_triplet_score(b: SimpleNamespace) -> None:
    # s_ij = s_i * s_j * s_rel (Eq. 15): (3,near,4) has the highest s_rel but the lowest s_ij.
    raw = b.scene(
        [
            b.fruit(1, "red", score=1.0),
            b.leaf(2, score=1.0),
            b.leaf(3, score=0.2),
            b.leaf(4, score=1.0),
        ],
        [b.rel(1, "occluded", 2, 0.5), b.rel(3, "near", 4, 1.0), b.rel(1, "occluded", 4, 0.3)],
    )
    report = _admit(raw, k_rel=2)
    assert _triplets(report) == [(1, "occluded", 2), (1, "occluded", 4)]
    assert _dropped(report) == {("relation", (3, "near", 4), "over_k_rel")}
    report1 = _admit(raw, k_rel=1)
    assert _triplets(report1) == [(1, "occluded", 2)]
    assert _admit(raw, k_rel=3).dropped == ()


def test_k_rel_applies_after_the_pair_gate(b: SimpleNamespace) -> None:
    raw = b.scene(
        [b.fruit(1, "red"), b.leaf(2), b.leaf(3)],
        [b.rel(1, "occluded", 2, 0.9), b.rel(1, "near", 2, 0.8), b.rel(1, "occluded", 3, 0.1)],
    )
    report = _admit(raw, k_rel=2)  # the duplicate (1,near,2) must not use up the budget
    assert _triplets(report) == [(1, "occluded", 2), (1, "occluded", 3)]


def test_k_rel_zero_drops_every_relation(b: SimpleNamespace) -> None:
    raw = b.scene([b.fruit(1, "red"), b.leaf(2)], [b.rel(1, "occluded", 2), b.rel(2, "near", 1)])
    report = _admit(raw, k_rel=0)
    assert _triplets(report) == []
    assert {d.reason for d in report.dropped} == {"over_k_rel"}


def test_k_rel_ties_are_deterministic(b: SimpleNamespace) -> None:
    objs = [b.fruit(1, "red"), b.leaf(2), b.leaf(3)]
    rels = [b.rel(3, "near", 2), b.rel(1, "occluded", 3), b.rel(1, "occluded", 2)]
    kept = {tuple(_triplets(_admit(b.scene(objs, order), k_rel=1))) for order in (rels, rels[::-1])}
    assert kept == {((1, "occluded", 2),)}  # occluded first (ontology order), then the lower ids


def test_k_rel_ties_go_to_the_predicate_first_in_the_ontology(b: SimpleNamespace) -> None:
    """Among equal s_ij, occluded (read by the rules) goes before near, and near before in_front_of,
    whatever the ids: the lowest (subject, predicate, object) would keep (1, in_front_of, 2)."""
    objs = [b.fruit(1, "red"), b.leaf(2), b.leaf(3), b.fruit(7, "green"), b.fruit(8, "green")]
    rels = [b.rel(1, "in_front_of", 2), b.rel(2, "near", 3), b.rel(8, "occluded", 3), b.rel(7, "near", 8)]
    assert ORDER[:4] == ("occluded", "attached_to", "near", "in_front_of")
    assert _triplets(_admit(b.scene(objs, rels), k_rel=1)) == [(8, "occluded", 3)]
    assert _triplets(_admit(b.scene(objs, rels), k_rel=3)) == [(2, "near", 3), (7, "near", 8), (8, "occluded", 3)]
    dropped = _dropped(_admit(b.scene(objs, rels), k_rel=3))
    assert dropped == {("relation", (1, "in_front_of", 2), "over_k_rel")}


def test_a_higher_score_still_beats_the_predicate_order(b: SimpleNamespace) -> None:
    objs = [b.fruit(1, "red"), b.leaf(2), b.leaf(3)]
    rels = [b.rel(1, "occluded", 2, 0.5), b.rel(3, "in_front_of", 2, 0.9)]
    assert _triplets(_admit(b.scene(objs, rels), k_rel=1)) == [(3, "in_front_of", 2)]


def test_a_ground_truth_scene_keeps_every_relation_unless_k_rel_is_given(b: SimpleNamespace) -> None:
    objs = [b.fruit(i, "green") for i in range(1, 20)]
    rels = [b.rel(i, "near", j) for i in range(1, 20) for j in range(1, 20) if i != j][:150]
    plain = scene_from_json(b.scene(objs, rels))
    truth = scene_from_json({**b.scene(objs, rels), "ground_truth": True})
    assert not plain.ground_truth and truth.ground_truth
    assert AdmissionConfig.for_scene(plain) == AdmissionConfig(0.05, 100)
    assert AdmissionConfig.for_scene(truth) == AdmissionConfig(0.05, 150)
    assert AdmissionConfig.for_scene(truth, 0.2, 7) == AdmissionConfig(0.2, 7)  # an explicit K_rel is honoured
    assert len(admit(truth, AdmissionConfig.for_scene(truth), ORDER).scene.relations) == 150
    assert len(admit(plain, AdmissionConfig.for_scene(plain), ORDER).scene.relations) == 100
    small = scene_from_json({**b.scene(objs[:2], rels[:1]), "ground_truth": True})
    assert AdmissionConfig.for_scene(small).k_rel == 100


def test_report_json_and_order_independence(b: SimpleNamespace) -> None:
    objs = [b.fruit(1, "red", score=0.9), b.leaf(2, score=0.01), b.leaf(3), b.leaf(4, score=0.02)]
    rels = [
        b.rel(1, "occluded", 2),
        b.rel(1, "occluded", 3, 0.4),
        b.rel(1, "near", 3, 0.6),
        b.rel(4, "near", 3),
        b.rel(3, "near", 1, 0.1),
    ]
    a = _admit(b.scene(objs, rels), k_rel=1)
    z = _admit(b.scene(objs[::-1], rels[::-1]), k_rel=1)
    assert a.to_json() == z.to_json()
    assert a.scene.relations == z.scene.relations
    js = a.to_json()
    assert set(js) == {"tau_det", "k_rel", "dropped"}
    assert js["tau_det"] == 0.05 and js["k_rel"] == 1
    assert all(set(d) == {"kind", "item", "reason"} for d in js["dropped"])
    assert {d["reason"] for d in js["dropped"]} == {
        "below_tau_det",
        "dangling",
        "pair_duplicate",
        "over_k_rel",
    }


def test_gate_keeps_scene_extras(b: SimpleNamespace) -> None:
    raw = b.scene([b.obj(1, "fruit", attrs=["red"], depth=0.5), b.leaf(2, score=0.01)], camera={"fx": 1.0})
    report = _admit(raw)
    assert report.scene.extras["camera"] == {"fx": 1.0}
    assert report.scene.objects[0].extras["depth"] == 0.5


@pytest.mark.parametrize(("tau", "k"), [(-0.1, 100), (1.5, 100), (0.05, -1)])
def test_bad_gate_config(tau: float, k: int) -> None:
    with pytest.raises(InputError):
        AdmissionConfig(tau_det=tau, k_rel=k)
