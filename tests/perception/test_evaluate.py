"""The full report and the Table 6 layout."""

from __future__ import annotations

import numpy as np
import pytest

from agrilogic.errors import InputError
from perception.evaluate import PAPER_TABLE6, EvalConfig, evaluate, recall_table, table6
from perception.graph import GroundTruth, Prediction, default_vocab, prediction_from_scene

V = default_vocab()
OCC, NEAR = V.predicate_index("occluded"), V.predicate_index("near")
FRUIT, LEAF = V.class_index("fruit"), V.class_index("leaf")


def perfect(gt: GroundTruth) -> Prediction:
    scores = np.zeros((len(gt.relations), len(V.predicates)))
    scores[np.arange(len(gt.relations)), gt.relations[:, 2]] = 1.0
    colours = np.zeros((gt.num_objects, 3))
    for k, c in enumerate(gt.colours):
        if c >= 0:
            colours[k, c] = 1.0
    return Prediction(gt.image_id, gt.boxes, gt.labels, np.ones(gt.num_objects), gt.relations[:, :2],
                      scores, colours)


GT = GroundTruth("a", [[0, 0, 10, 10], [5, 0, 20, 10]], [FRUIT, LEAF], [0, -1], [[0, 1, OCC], [1, 0, NEAR]])


def test_perfect_prediction_scores_one_everywhere():
    rep = evaluate([GT], [perfect(GT)], "sgdet")
    assert rep.relations.recall == {20: 1.0, 50: 1.0, 100: 1.0}
    assert rep.relations_nogc.recall[50] == 1.0
    assert rep.detection_map50 == pytest.approx(1.0)
    assert rep.object_accuracy == 1.0
    assert rep.attributes.recall[50] == 1.0
    assert rep.table6_row() == (100.0, 100.0, 100.0, 100.0, 100.0, 100.0)
    assert rep.to_json()["relations"]["per_predicate"]["50"]["in_front_of"] is None


def test_predcls_and_sgcls_cells_are_gt():
    rep = evaluate([GT], [perfect(GT)], "predcls")
    assert rep.table6_row()[:2] == (None, None) and rep.table6_row()[4:] == (None, None)
    assert evaluate([GT], [perfect(GT)], "sgcls").table6_row()[0] is None
    md = table6([rep])
    assert "| PredCls | this model | GT | GT | 100.0 | 100.0 | GT | GT |" in md
    assert "| SGDet | paper (Table 6) | 67.8 | 75.2 | 35.0 | 22.1 | 64.0 | 47.0 |" in md
    assert "R@20" in recall_table([rep])
    assert PAPER_TABLE6["sgcls"][1] == 85.8


def test_pairing_and_mode_are_checked():
    with pytest.raises(InputError, match="unknown mode"):
        evaluate([GT], [perfect(GT)], "phrdet")
    with pytest.raises(InputError, match="predictions"):
        evaluate([GT], [], "sgdet")
    other = perfect(GroundTruth("b", GT.boxes, GT.labels, GT.colours, GT.relations))
    with pytest.raises(InputError, match="paired"):
        evaluate([GT], [other], "sgdet")


def test_core_scene_as_prediction_and_plus_one_iou():
    scene = {"scene_id": "a", "objects": [
        {"id": 7, "class": "fruit", "bbox": [0, 0, 10, 10], "score": 0.9, "attributes": ["red"]},
        {"id": 9, "class": "leaf", "bbox": [5, 0, 20, 10], "score": 0.8}],
        "relations": [{"subject": 7, "predicate": "occluded", "object": 9, "score": 0.5}]}
    pred = prediction_from_scene(scene)
    rep = evaluate([GT], [pred], "sgdet", EvalConfig(ks=(1, 2)))
    assert rep.relations.recall == {1: 0.5, 2: 0.5}
    assert rep.relations.per_predicate[2] == {"occluded": 1.0, "attached_to": None, "near": 0.0,
                                              "in_front_of": None}
    assert evaluate([GT], [pred], "sgdet", EvalConfig(plus_one=True)).relations.recall[50] == 0.5
