"""Per-predicate recall of the admitted relations, scored with perception.recall on hand-made records."""

from __future__ import annotations

import copy
from typing import Any

import pytest

from agrilogic.eval.metrics.sgg_recall import restrict, score_records
from agrilogic.facts import build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.scene import scene_from_json
from perception.evaluate import evaluate
from perception.graph import ground_truth, prediction_from_scene

OBJECTS = [
    {"id": 1, "class": "fruit", "bbox": [100, 100, 140, 140], "score": 1.0, "attributes": ["red"]},
    {"id": 2, "class": "leaf", "bbox": [90, 80, 170, 130], "score": 1.0},
    {"id": 3, "class": "fruit", "bbox": [300, 100, 340, 140], "score": 1.0, "attributes": ["green"]},
    {"id": 4, "class": "leaf", "bbox": [290, 90, 360, 135], "score": 1.0},
]


def rel(s: int, p: str, o: int, score: float = 1.0) -> dict[str, Any]:
    return {"subject": s, "predicate": p, "object": o, "score": score}


def graph(scene_id: str, relations: list[dict[str, Any]],
          objects: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    return {"scene_id": scene_id, "objects": copy.deepcopy(objects or OBJECTS), "relations": relations}


def record(pair: str, gt: dict[str, Any], predicted: dict[str, Any] | None, label: str = "rules",
           perception: str = "noise:mild") -> dict[str, Any]:
    """A record the way run_trial fills it: both graphs and both FACT sets through the gates."""
    truth = build_facts(scene_from_json(gt, gt["scene_id"]), AdmissionConfig(k_rel=1_000_000))
    seen = predicted if predicted is not None else gt
    admitted = build_facts(scene_from_json(seen, seen["scene_id"]), AdmissionConfig())
    return {"trial_id": f"{pair}-{label}", "config": {"pair": pair, "label": label, "perception": perception},
            "scene": {"scene_id": gt["scene_id"], "ground_truth": gt, "predicted": predicted},
            "facts": {"ground_truth": list(truth.atoms()), "admitted": list(admitted.atoms()),
                      "gates": admitted.gates.to_json()}}


GT_A = graph("a", [rel(1, "occluded", 2), rel(3, "occluded", 4), rel(1, "near", 3)])
GT_B = graph("b", [rel(1, "occluded", 2)])
#: Scene a's perception misses (3, occluded, 4); scene b's finds everything (scores below 1).
SEEN_A = graph("a", [rel(1, "occluded", 2, 0.9), rel(1, "near", 3, 0.7)])
SEEN_B = graph("b", [rel(1, "occluded", 2, 0.6)])


def test_by_hand_per_predicate_and_overall() -> None:
    s = score_records([record("t0", GT_A, SEEN_A), record("t1", GT_B, SEEN_B)])
    assert s.status == "scored" and s.scored and s.ks == (50, 100) and s.scenes == 2  # K_rel = 100
    per = {p.predicate: p for p in s.predicates}
    assert per["occluded"].recall[50] == pytest.approx((1 / 2 + 1) / 2)  # averaged over the scenes holding it
    assert per["near"].recall[50] == 1.0 and per["attached_to"].recall[50] is None
    assert (per["occluded"].gt_triplets, per["occluded"].scenes, per["near"].scenes) == (3, 2, 1)
    assert s.recall[50] == pytest.approx((2 / 3 + 1) / 2)
    assert s.mean_recall[50] == pytest.approx((0.75 + 1.0) / 2)
    assert "perception.recall" in s.note


def test_same_numbers_as_the_sgg_evaluator() -> None:
    records = [record("t0", GT_A, SEEN_A), record("t1", GT_B, SEEN_B)]
    gts = [ground_truth(restrict(r["scene"]["ground_truth"], r["facts"]["ground_truth"])) for r in records]
    preds = [prediction_from_scene(restrict(r["scene"]["predicted"], r["facts"]["admitted"])) for r in records]
    expected = evaluate(gts, preds, "sgdet").relations
    s = score_records(records)
    assert {p.predicate: p.recall[50] for p in s.predicates} == expected.per_predicate[50]
    assert s.recall[50] == expected.recall[50]


def test_only_what_the_gates_admitted_counts() -> None:
    dim = copy.deepcopy(OBJECTS)
    dim[3]["score"] = 0.01  # below tau_det: leaf 4 and its relation never reach the planner
    seen = graph("a", [rel(1, "occluded", 2), rel(3, "occluded", 4), rel(1, "near", 3)], dim)
    r = record("t0", GT_A, seen)
    assert "rel(3,occluded,4)" not in r["facts"]["admitted"]
    per = {p.predicate: p.recall[50] for p in score_records([r]).predicates}
    assert per["occluded"] == 0.5 and per["near"] == 1.0


def test_a_misplaced_box_is_a_miss() -> None:
    moved = copy.deepcopy(OBJECTS)
    moved[1]["bbox"] = [400, 200, 480, 250]  # leaf 2 detected far away: IoU < 0.5
    r = record("t0", GT_B, graph("b", [rel(1, "occluded", 2)], moved))
    assert {p.predicate: p.recall[50] for p in score_records([r]).predicates}["occluded"] == 0.0


def test_paired_records_are_scored_once_and_k_rel_sets_the_second_k() -> None:
    records = [record("t0", GT_A, SEEN_A, "rules"), record("t0", GT_A, SEEN_A, "asp")]
    assert score_records(records).scenes == 1
    assert set(score_records(records).to_json()["recall"]) == {"50", "100"}
    for r in records:
        r["facts"]["gates"]["k_rel"] = 20  # every admitted relation is within R@50 already
    s = score_records(records)
    assert s.ks == (50,) and "K_rel = 20" in s.note


def test_ground_truth_perception_is_one_by_construction() -> None:
    s = score_records([record("t0", GT_A, None, perception="gt")])
    assert s.status == "by_construction" and not s.scored and s.predicates == ()
    assert "1.0 by construction" in s.note


def test_records_without_graphs_say_so() -> None:
    r = record("t0", GT_A, SEEN_A)
    r["scene"] = {"scene_id": "a"}
    s = score_records([r])
    assert s.status == "not_logged" and "not scored" in s.note


def test_restrict_keeps_only_admitted_atoms() -> None:
    out = restrict(GT_A, ["obj(1,fruit)", "obj(2,leaf)", "rel(1,occluded,2)", "rel(1,near,3)"])
    assert [o["id"] for o in out["objects"]] == [1, 2]
    assert out["relations"] == [rel(1, "occluded", 2), rel(1, "near", 3)]
    assert len(GT_A["objects"]) == 4  # the input is left alone


@pytest.mark.parametrize("damage", ["no object", "string objects", "not a graph"])
def test_a_hand_edited_logged_graph_is_one_scene_error(damage: str) -> None:
    from agrilogic.errors import SceneError

    r = copy.deepcopy(record("t0", GT_A, SEEN_A))
    predicted = r["scene"]["predicted"]
    if damage == "no object":
        del predicted["relations"][0]["object"]
    elif damage == "string objects":
        predicted["objects"] = "x"
    else:
        r["scene"]["predicted"] = "hello"
    with pytest.raises(SceneError, match=r"t0-rules: scene\.predicted") as err:
        score_records([r])
    assert "\n" not in err.value.one_line()
