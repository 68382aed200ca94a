"""What-if for issue #12: does the predicted `occluded` relation limit the decisions from pixels?

The asp planner ranks harvest targets by their occluders and prune targets by how many fruits a
leaf occludes (asp/planner.lp), and cooperation (Eq. 31) needs ``occluded(target, leaf)``. The
model's SGDet `occluded` R@50 is 17.6 against a ceiling of 41.8. This script re-plans every
record of an sgg campaign, with the record's own planner, seed and gate
(agrilogic/eval/replay/replanner.py), on three versions of its predicted graph, each with the
model's ``occluded`` relations of fruit subjects replaced:

* ``unchanged``: as logged;
* ``geometric``: ``occluded(f, o)`` for every non-fruit o nearer than fruit f (box depth) whose
  box covers at least 10 % of f's amodal box (a square of f's longer box side: fruits are
  spheres), the ground truth's share (agrilogic/sim/ground_truth.py) applied to boxes;
* ``gt_mapped``: the ground truth's ``occluded`` mapped onto the predicted ids through each
  detection's ``gt_id`` (a ceiling for any ``occluded`` predictor).

Prints the agreement with the reference per planner and variant, the precision and recall of
the model's and the geometric fruit ``occluded`` pairs against ``gt_mapped``, and, per planner,
the logged trials whose cooperation disagrees with the reference, split by whether the planner
re-planned after a gate rejection (``attempts`` > 1).

Usage: MUJOCO_GL=egl python benchmarks/sgg_occluded_whatif.py RUN_DIR/trials.jsonl [--planner asp]
"""

from __future__ import annotations

import argparse
import collections
import copy
import json
import sys
from typing import Any

from whatif_table import Rows, print_agreement

from agrilogic.eval.records.log import truth_ids
from agrilogic.eval.replay.replanner import Replanner, agrees, decision_of

MIN_SHARE = 0.10  # agrilogic/sim/ground_truth.py GTConfig.occluded_min_fraction
Box = tuple[float, float, float, float]


def amodal(b: list[float]) -> Box:
    x1, y1, x2, y2 = (float(v) for v in b)
    s, cx, cy = max(x2 - x1, y2 - y1), 0.5 * (x1 + x2), 0.5 * (y1 + y2)
    return cx - s / 2, cy - s / 2, cx + s / 2, cy + s / 2


def overlap(a: Box, b: list[float]) -> float:
    return max(0.0, min(a[2], b[2]) - max(a[0], b[0])) * max(0.0, min(a[3], b[3]) - max(a[1], b[1]))


def geometric(pred: dict[str, Any]) -> set[tuple[int, int]]:
    objs = [o for o in pred["objects"] if o.get("depth") is not None]
    out = set()
    for f in (o for o in objs if o["class"] == "fruit"):
        box = amodal(f["bbox"])
        area = max(1e-9, (box[2] - box[0]) * (box[3] - box[1]))
        out |= {(f["id"], o["id"]) for o in objs if o["class"] != "fruit"
                and float(o["depth"]) < float(f["depth"]) and overlap(box, o["bbox"]) / area >= MIN_SHARE}
    return out


def gt_mapped(pred: dict[str, Any], gt: dict[str, Any]) -> set[tuple[int, int]]:
    occ = {(r["subject"], r["object"]) for r in gt["relations"] if r["predicate"] == "occluded"}
    objs = [o for o in pred["objects"] if o.get("gt_id") is not None]
    return {(a["id"], b["id"]) for a in objs if a["class"] == "fruit" for b in objs
            if a["id"] != b["id"] and (a["gt_id"], b["gt_id"]) in occ}


def with_occluded(pred: dict[str, Any], pairs: set[tuple[int, int]]) -> dict[str, Any]:
    s = copy.deepcopy(pred)
    fruit = {o["id"] for o in s["objects"] if o["class"] == "fruit"}
    s["relations"] = [r for r in s["relations"] if not (r["predicate"] == "occluded" and r["subject"] in fruit)]
    s["relations"] += [{"subject": i, "predicate": "occluded", "object": j, "score": 1.0} for i, j in sorted(pairs)]
    return s


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trials", help="an sgg campaign's trials.jsonl")
    ap.add_argument("--planner", default=None, help="only these planner labels (comma-separated)")
    args = ap.parse_args(argv)
    labels = set(args.planner.split(",")) if args.planner else None
    with open(args.trials, encoding="utf-8") as f:
        records = [json.loads(line) for line in f if line.strip()]
    rows: Rows = {}
    counts = {"model": [0, 0], "geometric": [0, 0]}  # [pairs also in gt_mapped, pairs]
    n_truth = 0
    misses: dict[str, collections.Counter[str]] = {}
    for rec in records:
        label = rec["config"]["label"]
        if labels is not None and label not in labels:
            continue
        pred, gt, ref, truth = rec["scene"]["predicted"], rec["scene"]["ground_truth"], rec["reference"], truth_ids(rec)
        fruit = {o["id"] for o in pred["objects"] if o["class"] == "fruit"}
        model = {(r["subject"], r["object"]) for r in pred["relations"]
                 if r["predicate"] == "occluded" and r["subject"] in fruit}
        geo, true = geometric(pred), gt_mapped(pred, gt)
        n_truth += len(true)
        for key, got in (("model", model), ("geometric", geo)):
            counts[key][0] += len(got & true)
            counts[key][1] += len(got)
        rp = Replanner(rec)
        for name, scene in (("unchanged", pred), ("geometric", with_occluded(pred, geo)),
                            ("gt_mapped", with_occluded(pred, true))):
            got_ = agrees(decision_of(rp.plan(rp.facts(scene), scene)), ref, truth)
            rows.setdefault((label, name), []).append((str(ref["task"]), got_))
        plan = rec.get("plan") or {}
        if bool(plan.get("cooperation")) != bool(ref["cooperation"]):
            kind = "cooperative reference" if ref["cooperation"] else "single-arm reference"
            how = "after a gate rejection" if len(rec.get("attempts") or []) > 1 else "first plan"
            misses.setdefault(label, collections.Counter())[f"{kind}, {how}"] += 1
    print_agreement(rows, "occluded")
    for key, (hit, n) in counts.items():
        print(f"fruit occluded pairs, {key} against gt_mapped: precision {hit / max(1, n):.2f}, "
              f"recall {hit / max(1, n_truth):.2f} ({hit} of {n}, {n_truth} in gt_mapped; "
              "counted once per record)")
    for label, c in misses.items():
        print(f"{label}: logged cooperation disagrees with the reference in {sum(c.values())} trials: "
              + ", ".join(f"{k} {v}" for k, v in sorted(c.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
