"""perception/relations/fused.py: learned + geometric evidence, and the shipped calibration."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from agrilogic.errors import InputError
from perception.graph import Prediction, default_vocab, scene_json
from perception.relations.fused import WEIGHTS_FILE, FusedWeights, fit
from perception.relations.source import apply_source

_spec = importlib.util.spec_from_file_location("relation_scenes", Path(__file__).with_name("scenes.py"))
assert _spec is not None and _spec.loader is not None
scenes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scenes)
VOCAB = default_vocab()
PRED = VOCAB.predicates


def _missed_occlusion(leaf_in_front: bool = True) -> tuple[Prediction, object]:
    """The leaf-over-fruit scene with a learned head that says <fruit near leaf>, not occluded:
    it ranks `occluded` second (0.2 against 0.7), so the learned graph holds only `near`. (A head
    sure that it is not occluded, p = 0.02, outweighs the geometry in the shipped calibration:
    docs/perception.md, "Relations from geometry".)"""
    view, boxes, classes = scenes.leaf_and_fruit(leaf_in_front)
    row_fl, row_lf = np.full(len(PRED), 0.05), np.full(len(PRED), 0.05)
    row_fl[PRED.index("near")] = 0.7  # the head misses <fruit occluded leaf>
    row_fl[PRED.index("occluded")] = 0.2
    row_lf[PRED.index("near")] = 0.9
    pred = Prediction("s", boxes, [VOCAB.class_index(c) for c in classes], [0.95, 0.9], [[0, 1], [1, 0]],
                      [row_fl, row_lf], np.zeros((2, len(VOCAB.colours))))
    return pred, view


def _relations(pred: Prediction) -> set[tuple[int, str, int]]:
    return {(r["subject"], r["predicate"], r["object"]) for r in scene_json(pred, VOCAB)["relations"]}


def test_fused_recovers_an_occlusion_the_learned_head_missed() -> None:
    pred, view = _missed_occlusion()
    assert (0, "occluded", 1) not in _relations(pred)  # learned: near
    fused = apply_source(pred, "fused", view, tau_det=0.5)  # the shipped calibration
    assert (0, "occluded", 1) in _relations(fused)


def test_fused_does_not_invent_it_when_the_leaf_is_behind() -> None:
    pred, view = _missed_occlusion(leaf_in_front=False)
    assert (0, "occluded", 1) not in _relations(apply_source(pred, "fused", view, tau_det=0.5))


def test_a_pair_the_head_never_scored_takes_the_geometric_relation() -> None:
    pred, view = _missed_occlusion()
    added = Prediction("s", pred.boxes, pred.labels, pred.scores, np.zeros((0, 2)), np.zeros((0, len(PRED))),
                       pred.colour_scores)  # both detections added after the head ran (--pixel-objects)
    got = _relations(apply_source(added, "fused", view, tau_det=0.5))
    assert got == _relations(apply_source(added, "geometric", view, tau_det=0.5))
    assert (0, "occluded", 1) in got  # not read as a head sure of "no relation"
    one = Prediction("s", pred.boxes, pred.labels, pred.scores, pred.rel_pairs[:1], pred.rel_scores[:1],
                     pred.colour_scores)  # the head scored <fruit, leaf> only
    mixed = apply_source(one, "fused", view, tau_det=0.5)
    both = apply_source(pred, "fused", view, tau_det=0.5)
    assert {r for r in _relations(mixed) if r[0] == 0} == {r for r in _relations(both) if r[0] == 0}
    assert (1, "in_front_of", 0) in _relations(mixed)  # the unscored pair: geometry's


def test_learned_is_returned_unchanged_and_geometric_ignores_the_head() -> None:
    pred, view = _missed_occlusion()
    assert apply_source(pred, "learned", None, tau_det=0.5) is pred
    geo = _relations(apply_source(pred, "geometric", view, tau_det=0.5))
    assert (0, "occluded", 1) in geo and (1, "in_front_of", 0) in geo
    assert not {r for r in geo if r[1] == "near"}  # the head's near is not geometry's


def test_depth_sources_need_a_view_and_an_aligned_image() -> None:
    pred, view = _missed_occlusion()
    with pytest.raises(InputError, match="need the aligned depth image"):
        apply_source(pred, "fused", None, tau_det=0.5)
    with pytest.raises(InputError, match="unknown relation source"):
        apply_source(pred, "magic", view, tau_det=0.5)
    with pytest.raises(InputError, match="must be aligned"):
        apply_source(pred, "geometric", view, tau_det=0.5, image_hw=(10, 10))


def test_the_shipped_weights_load_and_trust_geometry_for_occlusion() -> None:
    w = FusedWeights.load()
    assert set(w.weights) == set(PRED)
    assert w.weights["occluded"][2] > 0  # geometric evidence raises the odds of <occluded>
    assert FusedWeights.load(WEIGHTS_FILE) == w


def test_a_broken_weights_file_is_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "fused.json"
    bad.write_text('{"predicates": {"occluded": {"bias": 1}}}', encoding="utf-8")
    with pytest.raises(InputError, match="not a fused-relation weights file"):
        FusedWeights.load(bad)


def test_fit_separates_what_the_features_separate() -> None:
    rng = np.random.default_rng(0)
    g = rng.integers(0, 2, 400).astype(float)
    y = (g + rng.normal(0, 0.3, 400) > 0.5).astype(float)
    x = np.stack([np.ones(400), rng.normal(0, 1, 400), g, np.zeros(400)], axis=1)
    w = fit(x, y)
    assert w[2] > 2.0 and abs(w[1]) < 0.5
    with pytest.raises(InputError):
        fit(np.zeros((0, 4)), np.zeros(0))
