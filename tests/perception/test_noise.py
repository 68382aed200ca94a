"""The perception error model: seeded, each error source does what it says, presets behave."""

from __future__ import annotations

from types import MappingProxyType as ro

import pytest

from agrilogic.errors import InputError
from agrilogic.scene import Scene, scene_from_json
from perception.data.synthetic import draw_canopy
from perception.evaluate import evaluate
from perception.graph import ground_truth, prediction_from_scene
from perception.noise import PRESETS, ErrorModel, perturb, perturb_scene, preset, scale_relations


def scene(seed: int = 1) -> Scene:
    return scene_from_json(draw_canopy(seed)[1])


def triplets(s: Scene) -> set[tuple[int, str, int]]:
    return {(r.subject, r.predicate, r.object) for r in s.relations}


def test_perfect_is_the_identity():
    gt = scene()
    out = perturb_scene(gt, "perfect", seed=3)
    assert [(o.id, o.cls, o.bbox_px, o.attributes) for o in out.objects] == [
        (o.id, o.cls, o.bbox_px, o.attributes) for o in gt.objects]
    assert triplets(out) == triplets(gt)
    assert out.extras["perception_error_seed"] == 3


def test_a_perturbed_scene_is_no_longer_ground_truth():
    truth = scene_from_json({**draw_canopy(1)[1], "ground_truth": True})
    assert truth.ground_truth
    out = perturb_scene(truth, "perfect", seed=3)
    assert not out.ground_truth and "ground_truth" not in perturb(truth, PRESETS["mild"], seed=3)


def test_seeded_and_valid():
    gt = scene()
    a, b, c = (perturb(gt, PRESETS["paper_sgdet"], seed=s) for s in (7, 7, 8))
    assert a == b and a != c
    scene_from_json(a)  # a valid core scene


def test_each_error_source():
    gt = scene()
    fruits = {o.id for o in gt.objects if o.cls == "fruit"}
    out = perturb_scene(gt, ErrorModel(object_miss=ro({"fruit": 1.0})), 0)
    assert not fruits & {o.id for o in out.objects}
    assert all(r.subject not in fruits and r.object not in fruits for r in out.relations)
    out = perturb_scene(gt, ErrorModel(relation_miss=ro({"occluded": 1.0})), 0)
    assert triplets(out) == {t for t in triplets(gt) if t[1] != "occluded"}
    out = perturb_scene(gt, ErrorModel(relation_fp=ro({"near": 1.0})), 0)
    n = len(gt.objects)
    assert sum(r.predicate == "near" for r in out.relations) == n * (n - 1)
    out = perturb_scene(gt, ErrorModel(label_confusion=ro({"fruit": ro({"leaf": 1.0})})), 0)
    assert all(o.cls == "leaf" and not o.attributes for o in out.objects if o.id in fruits)
    out = perturb_scene(gt, ErrorModel(colour_confusion=ro({c: ro({"green": 1.0}) for c in ("red", "yellow")})), 0)
    assert all(o.attributes == ("green",) for o in out.objects if o.id in fruits)
    out = perturb_scene(gt, ErrorModel(false_objects=5.0), 0)
    assert len(out.objects) > len(gt.objects) and min(o.id for o in out.objects[len(gt.objects):]) > max(fruits)
    out = perturb_scene(gt, ErrorModel(object_score_tp=0.7, score_concentration=50.0), 0)
    assert 0.5 < sum(o.score for o in out.objects) / len(out.objects) < 0.9


def test_checks_and_sweeps():
    with pytest.raises(InputError, match="rate must be in"):
        ErrorModel(object_miss=ro({"fruit": 1.5}))
    with pytest.raises(InputError, match="sum to <= 1"):
        ErrorModel(label_confusion=ro({"fruit": ro({"leaf": 0.7, "stem": 0.6})}))
    with pytest.raises(InputError, match="unknown preset"):
        preset("terrible")
    none = scale_relations(preset("paper_sgdet"), 0.0)
    assert set(none.relation_miss.values()) == {0.0} and set(none.relation_fp.values()) == {0.0}
    assert scale_relations(preset("mild"), 2.0).relation_miss["occluded"] == pytest.approx(0.2)


def test_paper_sgdet_degrades_the_standard_metrics():
    gts = [scene(s) for s in range(12)]
    perfect = evaluate([ground_truth(g) for g in gts], [prediction_from_scene(g) for g in gts], "sgdet")
    noisy = [perturb_scene(g, "paper_sgdet", k) for k, g in enumerate(gts)]
    rep = evaluate([ground_truth(g) for g in gts], [prediction_from_scene(s) for s in noisy], "sgdet")
    assert rep.relations.recall[50] < 0.6 * perfect.relations.recall[50]
    assert 0.4 < rep.detection_map50 < 0.9 and 0.6 < rep.object_accuracy < 0.95
