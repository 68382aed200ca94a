"""Which relations a predicted scene graph carries: ``learned``, ``geometric`` or ``fused``.

* ``learned``: the model's relation head as it is (the paper's Motifs, RGB only); the
  prediction is returned unchanged, so its output is byte-identical to before this option.
* ``geometric``: every relation from the boxes and the aligned depth image
  (:mod:`perception.relations.geometric`); the learned head's scores are not used.
* ``fused``: the learned scores and the geometric evidence combined by the calibrated model of
  :mod:`perception.relations.fused`. A pair the learned head never scored (a detection added
  after it ran: ``--pixel-objects``, :mod:`perception.pixels.objects`) takes the geometric
  relation instead; "not scored" is not "scored 0".

Only detections at or above the admission gate's ``tau_det`` take part in the geometry (lower
ones are dropped by the gate anyway, Eq. 20, and would split the pixels of the objects they
duplicate); pairs with a lower one keep the learned scores under ``fused`` and get none under
``geometric``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from agrilogic.errors import InputError
from perception.graph import Prediction, Vocab, default_vocab, merge_pairs
from perception.relations.depth import DepthView
from perception.relations.fused import FusedWeights, features, fused_probabilities, fused_scores
from perception.relations.geometric import DEFAULT_CONFIG, GeometricConfig, first_held, holds, relation_evidence

SOURCES = ("learned", "geometric", "fused")
#: What ``sgg predict`` (given a depth image) and ``campaign --perception sgg`` use when no
#: ``--relations`` is given: chosen on the validation trials (docs/perception.md, "Relations from geometry").
DEFAULT_SOURCE = "fused"


def resolve_source(requested: str | None, has_depth: bool) -> str:
    """``requested``, or with none: :data:`DEFAULT_SOURCE` when an aligned depth image is at hand,
    else ``learned`` (the RGB-only head, which needs none)."""
    if requested is not None:
        return requested
    return DEFAULT_SOURCE if has_depth else "learned"


def check_source(source: str, view: DepthView | None) -> None:
    """Raises InputError for an unknown source, or a depth-based one without a depth view."""
    if source not in SOURCES:
        raise InputError("--relations", f"unknown relation source {source!r} (expected one of: {', '.join(SOURCES)})")
    if source != "learned" and view is None:
        raise InputError("--relations", f"{source} relations need the aligned depth image and the camera "
                                        "intrinsics (sgg predict: --depth FILE --camera FILE)")


def learned_matrix(pred: Prediction, n_r: int) -> np.ndarray:
    """(N, N, |R|) the learned head's probabilities, 0 on pairs it did not score."""
    n = len(pred.labels)
    out = np.zeros((n, n, n_r))
    pairs, scores = merge_pairs(pred.rel_pairs, pred.rel_scores)
    if len(pairs) and scores.shape[1] == n_r:
        out[pairs[:, 0], pairs[:, 1]] = np.maximum(scores, 0.0)
    return out


def scored_pairs(pred: Prediction) -> np.ndarray:
    """(N, N) which ordered pairs the learned head scored."""
    n = len(pred.labels)
    out = np.zeros((n, n), dtype=bool)
    pairs = np.asarray(pred.rel_pairs, dtype=np.int64).reshape(-1, 2)
    out[pairs[:, 0], pairs[:, 1]] = True
    return out


def apply_source(pred: Prediction, source: str, view: DepthView | None, tau_det: float,
                 vocab: Vocab | None = None, weights: FusedWeights | None = None,
                 config: GeometricConfig = DEFAULT_CONFIG, image_hw: tuple[int, int] | None = None) -> Prediction:
    """``pred`` with the relations of ``source`` (module docstring); boxes, labels, scores and
    colours unchanged.

    Raises:
        InputError: an unknown source, a depth-based one without ``view``, or a depth image whose
            (height, width) is not ``image_hw``, the RGB image's (when given).
    """
    check_source(source, view)
    if source == "learned":
        return pred
    assert view is not None
    vocab = vocab or default_vocab()
    if image_hw is not None and tuple(image_hw) != view.shape:
        raise InputError("--depth", f"the depth image is {view.shape[1]}x{view.shape[0]}, the RGB image "
                                    f"{image_hw[1]}x{image_hw[0]}: they must be aligned")
    classes = [vocab.classes[int(c)] for c in pred.labels]
    n, n_r = len(classes), len(vocab.predicates)
    active = np.asarray(pred.scores) >= tau_det
    fruit = np.array([c == "fruit" for c in classes], dtype=bool)
    ev = relation_evidence(np.asarray(pred.boxes), classes, view, active, config)
    both = ev.active[:, None] & ev.active[None, :] & ~np.eye(n, dtype=bool)
    if source == "geometric":
        rows = first_held(holds(ev, vocab.predicates, config)).astype(np.float64)
    else:
        learned = learned_matrix(pred, n_r)
        w = weights or FusedWeights.load()
        fused = fused_scores(fused_probabilities(features(ev, learned, vocab.predicates, fruit, config),
                                                 vocab.predicates, w), [w.threshold_of(p) for p in vocab.predicates])
        rows = np.where(both[:, :, None], fused, learned)
        unscored = both & ~scored_pairs(pred)
        if unscored.any():
            rows = np.where(unscored[:, :, None], first_held(holds(ev, vocab.predicates, config)), rows)
    keep = rows.max(axis=-1) > 0.0 if n else np.zeros((0, 0), bool)
    ii, jj = np.nonzero(keep)
    return replace(pred, rel_pairs=np.stack([ii, jj], axis=1).reshape(-1, 2), rel_scores=rows[ii, jj].reshape(-1, n_r))
