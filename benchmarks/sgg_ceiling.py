"""Where the decisions from pixels are lost (issue #27): a ladder of oracle graphs, re-planned.

On the frames that ``benchmarks/sgg_relations.py collect`` kept (each one identical to its gt
campaign trial's), every rung re-plans with the gt campaign's planners, seeds and motion gate
(``benchmarks/sgg_relations_decisions.py replan``), each time on a graph in which one more part
is taken from the ground truth instead of the model:

* ``truth``: the ground truth's objects and relations, through the sgg path (the admission
  gates of Eqs. 15 and 20 and the placement from the depth image). Decision agreement here is
  what a perfect scene-graph model would reach.
* ``truth-objects``: the ground truth's objects (boxes, classes, colours, score 1), relations
  from the geometric source (``perception/relations/geometric.py``): the relation source alone.
* ``model``: the shipped model's detections, relations from the source; then the same with
  one part from the ground truth (each detection matched one to one to the ground-truth
  object of its class with the highest IoU >= ``MATCH_IOU``): ``+boxes`` (a matched detection
  takes its object's box), ``+colours`` (its colour), ``+missed`` (every unmatched object
  added), ``-false`` (unmatched detections dropped), and all four.

Each rung runs twice: with the relation budget K_rel = 100 (the paper's, the sgg default) and
with every relation kept (as ``--perception gt`` does).

Usage (``MUJOCO_GL=egl``, from the repository root):

  python benchmarks/sgg_ceiling.py DATA GT_RUN [--source geometric] [--rungs truth,model,...] [--classes leaf]

``--classes`` takes the detection parts from the ground truth for those classes only: how much of
the detector's gap one class holds (the leaves decide the pruning target, the fruits the others).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

#: A detection and a ground-truth object of its class are the same object from this IoU on.
MATCH_IOU = 0.3
#: The rungs, each a set of parts taken from the ground truth ("objects", "relations" or
#: the detection parts "boxes", "colours", "missed", "false").
RUNGS: dict[str, frozenset[str]] = {
    "truth": frozenset({"objects", "relations"}),
    "truth-objects": frozenset({"objects"}),
    "model": frozenset(),
    "model+boxes": frozenset({"boxes"}),
    "model+colours": frozenset({"colours"}),
    "model+missed": frozenset({"missed"}),
    "model-false": frozenset({"false"}),
    "model+all four": frozenset({"boxes", "colours", "missed", "false"}),
}


def _all_pairs(n: int) -> np.ndarray:
    return np.array([(i, j) for i in range(n) for j in range(n) if i != j], dtype=np.int64).reshape(-1, 2)


def _one_hot(colours: np.ndarray, n_colours: int) -> np.ndarray:
    """Colour probabilities from class indices (-1, no colour, reads as the second colour)."""
    out = np.zeros((len(colours), n_colours))
    for i, c in enumerate(colours.tolist()):
        out[i, c if c >= 0 else min(1, n_colours - 1)] = 1.0
    return out


def truth_prediction(pred: Any, gt: Any, relations: bool, n_predicates: int, n_colours: int) -> Any:
    """The ground truth's objects as a prediction (score 1) over every ordered pair; with
    ``relations`` its relations scored 1 and all else 0 (else all 0: a source supplies them)."""
    from perception.graph import Prediction

    n = len(gt.labels)
    pairs = _all_pairs(n)
    scores = np.zeros((len(pairs), n_predicates))
    if relations:
        index = {(i, j): k for k, (i, j) in enumerate(pairs.tolist())}
        for s, o, r in gt.relations.tolist():
            scores[index[(s, o)], r] = 1.0
    return Prediction(pred.image_id, gt.boxes, gt.labels, np.ones(n), pairs, scores, _one_hot(gt.colours, n_colours))


def match(pred_boxes: np.ndarray, pred_labels: np.ndarray, gt: Any, min_iou: float = MATCH_IOU) -> dict[int, int]:
    """Detection index -> ground-truth index, one to one, same class, highest IoU first."""
    from perception.boxes import iou_matrix

    if len(pred_boxes) == 0 or len(gt.labels) == 0:
        return {}
    iou = iou_matrix(pred_boxes, gt.boxes)
    iou[pred_labels[:, None] != gt.labels[None, :]] = 0.0
    out: dict[int, int] = {}
    taken: set[int] = set()
    for flat in np.argsort(-iou, axis=None):
        d, g = divmod(int(flat), iou.shape[1])
        if iou[d, g] < min_iou:
            break
        if d not in out and g not in taken:
            out[d] = g
            taken.add(g)
    return out


def with_truth_parts(pred: Any, gt: Any, parts: frozenset[str], tau_det: float, n_colours: int,
                     classes: frozenset[int] | None = None) -> Any:
    """The model's detections scored >= ``tau_det`` with ``parts`` taken from the ground truth,
    over every ordered pair, relation scores 0 (the geometric source supplies relations). With
    ``classes`` (class indices), only the detections and objects of those classes change: one
    class's share of the gap (the leaves', the fruits')."""
    from perception.graph import Prediction

    keep = np.flatnonzero(pred.scores >= tau_det)
    boxes, labels = np.array(pred.boxes[keep], dtype=np.float64), np.array(pred.labels[keep])
    scores = np.array(pred.scores[keep], dtype=np.float64)
    colours = (np.array(pred.colour_scores[keep], dtype=np.float64) if pred.colour_scores is not None
               else np.zeros((len(keep), n_colours)))
    m = match(boxes, labels, gt)
    def in_classes(label: int) -> bool:
        return classes is None or int(label) in classes

    truth_colours = _one_hot(gt.colours, n_colours)
    for d, g in m.items():
        if not in_classes(gt.labels[g]):
            continue
        if "boxes" in parts:
            boxes[d] = gt.boxes[g]
        if "colours" in parts and gt.colours[g] >= 0:
            colours[d] = truth_colours[g]
    if "false" in parts:
        kept = np.array([d for d in range(len(labels)) if d in m or not in_classes(labels[d])], dtype=np.int64)
        boxes, labels, scores, colours = boxes[kept], labels[kept], scores[kept], colours[kept]
    if "missed" in parts:
        matched = set(m.values())
        missed = np.array([g for g in range(len(gt.labels)) if g not in matched and in_classes(gt.labels[g])],
                          dtype=np.int64)
        boxes = np.vstack([boxes.reshape(-1, 4), gt.boxes[missed].reshape(-1, 4)])
        labels = np.concatenate([labels, gt.labels[missed]])
        scores = np.concatenate([scores, np.ones(len(missed))])
        colours = np.vstack([colours.reshape(-1, n_colours), truth_colours[missed].reshape(-1, n_colours)])
    n = len(labels)
    pairs = _all_pairs(n)
    return Prediction(pred.image_id, boxes, labels, scores, pairs, np.zeros((len(pairs), 4)), colours)


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path, help="frames from sgg_relations.py collect")
    ap.add_argument("gt_run", type=Path, help="the gt campaign they came from")
    ap.add_argument("--source", default="geometric", help="relation source of the rungs without true relations")
    ap.add_argument("--rungs", default=",".join(RUNGS))
    ap.add_argument("--tau-det", type=float, default=0.5)
    ap.add_argument("--classes", default=None,
                    help="take the detection parts from the ground truth for these classes only (e.g. leaf)")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from sgg_relations_decisions import ALL_RELATIONS, agreement, replan

    from perception.graph import default_vocab

    vocab = default_vocab()
    n_p, n_c = len(vocab.predicates), len(vocab.colours)
    classes = None
    if args.classes is not None:
        unknown = sorted(set(args.classes.split(",")) - set(vocab.classes))
        if unknown:
            ap.error(f"--classes: unknown class {', '.join(unknown)} (the vocabulary has {', '.join(vocab.classes)})")
        classes = frozenset(vocab.classes.index(c) for c in args.classes.split(","))
    print("| rung | K_rel | planner | decision | task | target | cooperation |\n|---|---|---|---:|---:|---:|---:|")
    for rung in args.rungs.split(","):
        parts = RUNGS[rung]

        def transform(pred: Any, gt: Any, view: Any, parts: frozenset[str] = parts) -> Any:
            if "objects" in parts:
                return truth_prediction(pred, gt, "relations" in parts, n_p, n_c)
            return with_truth_parts(pred, gt, parts, args.tau_det, n_c, classes)

        # true relations are scored by the (otherwise unused) learned head's channel
        source = "learned" if "relations" in parts else args.source
        for k_rel, shown in ((100, "100"), (ALL_RELATIONS, "all")):
            rows = replan(args.data, args.gt_run, [source], args.tau_det, k_rel, None, transform, quiet=True)
            for label in sorted({k[2] for k in rows}):
                ok, n, part = agreement([r for k, r in sorted(rows.items()) if k[2] == label])
                print(f"| {rung} | {shown} | {label} | {ok / max(1, n):.2f} ({ok}/{n}) | {part[0]}/{n} | "
                      f"{part[1]}/{n} | {part[2]}/{n} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
