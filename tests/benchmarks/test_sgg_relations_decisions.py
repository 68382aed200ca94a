"""benchmarks/sgg_relations_decisions.py: the fused source with a geometric fallback for added objects."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))

import sgg_relations_decisions as srd  # noqa: E402

from perception.graph import Prediction, default_vocab  # noqa: E402
from perception.relations.source import apply_source  # noqa: E402

_spec = importlib.util.spec_from_file_location("relation_scenes", ROOT / "tests/perception/relations/scenes.py")
assert _spec is not None and _spec.loader is not None
scenes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scenes)
VOCAB = default_vocab()
OCC = VOCAB.predicates.index("occluded")


def _pred(pairs: list[tuple[int, int]]) -> tuple[Prediction, object]:
    """The hand-made fruit half behind a leaf, with learned scores (all 0.25) on ``pairs`` only."""
    view, boxes, classes = scenes.leaf_and_fruit(leaf_in_front=True)
    labels = [VOCAB.classes.index(c) for c in classes]
    scores = np.full((len(pairs), len(VOCAB.predicates)), 0.25)
    return Prediction("hand", boxes, labels, [0.9, 0.9], np.array(pairs).reshape(-1, 2), scores), view


def _occluded(pred: Prediction) -> set[tuple[int, int]]:
    rs = np.asarray(pred.rel_scores).reshape(len(pred.rel_pairs), len(VOCAB.predicates))
    return {(int(a), int(b)) for (a, b), s in zip(pred.rel_pairs, rs, strict=True) if s[OCC] > 0}


def test_pairs_the_learned_head_never_scored_take_the_geometric_relation() -> None:
    pred, view = _pred([])  # the leaf and the fruit were added after the head ran
    assert (0, 1) not in _occluded(apply_source(pred, "fused", view, 0.5))  # fused reads "not scored" as 0
    assert (0, 1) in _occluded(apply_source(pred, "geometric", view, 0.5))
    assert (0, 1) in _occluded(srd.fused_or_geometric(pred, view, 0.5))


def test_scored_pairs_keep_the_fused_relation() -> None:
    pred, view = _pred([(0, 1), (1, 0)])
    fused, both = apply_source(pred, "fused", view, 0.5), srd.fused_or_geometric(pred, view, 0.5)
    assert np.array_equal(np.asarray(fused.rel_pairs), np.asarray(both.rel_pairs))
    assert np.allclose(np.asarray(fused.rel_scores), np.asarray(both.rel_scores))
