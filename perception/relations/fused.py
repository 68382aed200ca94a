"""Learned and geometric evidence combined: one calibrated logistic model per predicate.

For predicate r on the ordered pair (i, j) the fused probability is

    q_r = sigmoid(w_0 + w_1 logit(p_r) + w_2 g_r + w_3 f_r + w_4 g_r [i is a fruit])

where p_r is the learned head's P(r | v_i, v_j) (the Motifs softmax, background excluded),
g_r is 1 when the geometric source holds r on the pair (:func:`perception.relations.geometric.holds`)
and f_r is r's continuous geometric measure in [0, 1] (:func:`features`); the last term lets the
calibration trust geometry more on a fruit (a sphere, whose hidden part the amodal disc knows)
than on a thin organ (whose hidden part it does not). The weights are fitted
(:func:`fit`, L2-regularised Newton steps) on the validation seeds' detections matched to the
ground truth (``benchmarks/sgg_relations.py calibrate``) and ship in ``fused.json`` beside this
module. A relation is emitted where q_r >= its predicate's ``threshold`` (chosen with the weights,
on the same frames: the q that maximises F1 there, since the predicates are rare and 0.5 would
keep almost none of them); several on one pair: the first in ontology order wins (the gate's
tie-break on the ground truth, Eq. 20), scored q_r, which then enters the triplet score
s_i s_j q_r (Eq. 15).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agrilogic.errors import InputError
from perception.relations.geometric import DEFAULT_CONFIG, Evidence, GeometricConfig, first_held, holds

WEIGHTS_FILE = Path(__file__).resolve().parent / "fused.json"
FEATURES = ("bias", "learned_logit", "geometric", "measure", "geometric_fruit_subject")
NEAR_SCALE_M = 0.2  # distances beyond this read as "far" (measure 1)


@dataclass(frozen=True)
class FusedWeights:
    """Per predicate, the weights of :data:`FEATURES` and the emission threshold on q
    (``threshold`` for a predicate without its own)."""

    weights: Mapping[str, tuple[float, ...]]
    threshold: float = 0.5
    thresholds: Mapping[str, float] = dataclasses.field(default_factory=dict)

    def threshold_of(self, predicate: str) -> float:
        return float(self.thresholds.get(predicate, self.threshold))

    @staticmethod
    def load(path: Path = WEIGHTS_FILE) -> FusedWeights:
        """Read ``fused.json``. Raises InputError on a missing or malformed file."""
        try:
            raw = json.loads(path.read_text(encoding="utf-8"))
            weights = {str(p): tuple(float(w[f]) for f in FEATURES) for p, w in raw["predicates"].items()}
            threshold = float(raw.get("threshold", 0.5))
            thresholds = {str(p): float(w["threshold"]) for p, w in raw["predicates"].items() if "threshold" in w}
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            raise InputError(path.name, f"not a fused-relation weights file ({exc})") from None
        return FusedWeights(weights, threshold, thresholds)

    def to_json(self, extra: Mapping[str, object] | None = None) -> dict[str, object]:
        out: dict[str, object] = dict(extra or {})
        out["threshold"] = self.threshold
        predicates = {p: dict(zip(FEATURES, (round(x, 6) for x in w), strict=True))
                      for p, w in sorted(self.weights.items())}
        out["predicates"] = predicates
        for p, t in self.thresholds.items():
            predicates[p]["threshold"] = round(float(t), 6)
        return out


def _logit(p: np.ndarray) -> np.ndarray:
    q = np.clip(p, 1e-4, 1 - 1e-4)
    return np.asarray(np.log(q / (1 - q)))


def features(evidence: Evidence, learned: np.ndarray, predicates: Sequence[str], fruit: np.ndarray,
             config: GeometricConfig = DEFAULT_CONFIG) -> np.ndarray:
    """(N, N, |R|, |FEATURES|) inputs of the fused model.

    Args:
        learned: (N, N, |R|) the learned head's probabilities (0 where the head scored no pair).
        fruit: (N,) which detections are fruit.
    """
    n = len(evidence.area)
    held = holds(evidence, predicates, config).astype(np.float64)
    far = np.clip(np.where(np.isfinite(evidence.distance_m), evidence.distance_m, NEAR_SCALE_M), 0, NEAR_SCALE_M)
    measure = {"occluded": np.clip(evidence.share, 0, 1), "in_front_of": np.clip(evidence.share.T, 0, 1),
               "near": far / NEAR_SCALE_M, "attached_to": far / NEAR_SCALE_M}
    out = np.zeros((n, n, len(predicates), len(FEATURES)))
    out[..., 0] = 1.0
    out[..., 1] = _logit(learned)
    out[..., 2] = held
    for k, p in enumerate(predicates):
        out[:, :, k, 3] = measure.get(p, np.zeros((n, n)))
    out[..., 4] = held * np.asarray(fruit, dtype=np.float64).reshape(n, 1, 1)
    return out


def fused_probabilities(x: np.ndarray, predicates: Sequence[str], weights: FusedWeights) -> np.ndarray:
    """(N, N, |R|) q_r from :func:`features`; a predicate without weights keeps its learned p."""
    q = np.zeros(x.shape[:-1])
    for k, p in enumerate(predicates):
        w = weights.weights.get(p)
        if w is None:
            q[..., k] = 1.0 / (1.0 + np.exp(-x[..., k, 1]))
        else:
            q[..., k] = 1.0 / (1.0 + np.exp(-(x[..., k, :] @ np.asarray(w))))
    return q


def fused_scores(q: np.ndarray, threshold: float | Sequence[float]) -> np.ndarray:
    """(N, N, |R|): q on the one predicate kept per pair (first in ontology order at or above
    its ``threshold``: one for all, or one per predicate), 0 elsewhere."""
    return np.where(first_held(q >= np.asarray(threshold, dtype=np.float64)), q, 0.0)


def best_threshold(q: np.ndarray, y: np.ndarray) -> float:
    """The q threshold with the highest F1 of ``q >= t`` against labels ``y`` (0.5 without positives)."""
    q, y = np.asarray(q, dtype=np.float64).ravel(), np.asarray(y, dtype=bool).ravel()
    if not y.any():
        return 0.5
    order = np.argsort(-q, kind="stable")
    tp = np.cumsum(y[order])
    k = np.arange(1, len(q) + 1)
    f1 = 2 * tp / (k + y.sum())
    best = int(np.argmax(f1))
    return float(q[order][best])


def fit(x: np.ndarray, y: np.ndarray, l2: float = 1.0, steps: int = 50) -> tuple[float, ...]:
    """Logistic-regression weights for rows ``x`` (M, F) and labels ``y`` (M,) in {0, 1}.

    Newton steps on the L2-regularised log-likelihood (the bias is not regularised);
    deterministic. Raises InputError when there are no rows.
    """
    x = np.asarray(x, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    if x.ndim != 2 or len(x) == 0:
        raise InputError("fit", "no calibration rows")
    w = np.zeros(x.shape[1])
    reg = np.full(x.shape[1], l2)
    reg[0] = 1e-6
    for _ in range(steps):
        p = 1.0 / (1.0 + np.exp(-(x @ w)))
        grad = x.T @ (p - y) + reg * w
        hess = (x * (p * (1 - p))[:, None]).T @ x + np.diag(reg)
        step = np.linalg.solve(hess, grad)
        w -= step
        if np.max(np.abs(step)) < 1e-8:
            break
    return tuple(float(v) for v in w)
