"""What-if for issue #12: does the predicted `near` relation limit the decisions from pixels?

Under ``--perception sgg`` the decision planned on the model's graph agrees with the one
planned on the ground truth in few trials. Thinning reads clusters of unripe fruits linked
by ``near`` (asp/agronomy.lp, asp/reference.lp). On the ground truth ``near`` is geometric
(agrilogic/sim/ground_truth.py: surfaces within ``near_max_m`` = 0.04 m); the model predicts
it. This script re-plans every record of an sgg campaign, with the record's own planner,
seed and gate (agrilogic/eval/replay/replanner.py), on three versions of its predicted graph:

* ``unchanged``: as logged (checks that re-planning reproduces the logged decision);
* ``geometric``: the model's ``near`` dropped, and ``near`` added both ways between
  predicted fruits whose spheres (box centre back-projected at the box's depth and pushed
  back by the radius, radius = half the mean box side at that depth) lie within 0.04 m;
* ``gt_mapped``: the ground truth's fruit-fruit ``near`` mapped onto the predicted ids
  through each detection's ``gt_id`` (a ceiling for any ``near`` predictor).

Prints decision / task / target / cooperation agreement with the reference per planner
and variant, and the decision agreement per reference task.

Usage: MUJOCO_GL=egl python benchmarks/sgg_near_whatif.py RUN_DIR/trials.jsonl
"""

from __future__ import annotations

import copy
import json
import math
import sys
from itertools import combinations
from typing import Any

from agrilogic.eval.records.log import truth_ids
from agrilogic.eval.replay.replanner import Replanner, agrees, decision_of

NEAR_MAX_M = 0.04  # agrilogic/sim/ground_truth.py GTConfig.near_max_m
KEYS = ("decision", "task", "target", "cooperation")


def sphere(o: dict[str, Any], cam: dict[str, Any]) -> tuple[list[float], float]:
    """(centre [m, camera frame], radius [m]) of a predicted box at its depth."""
    x1, y1, x2, y2 = (float(v) for v in o["bbox"])
    z = float(o["depth"])
    fx, fy, cx, cy = (float(cam[k]) for k in ("fx", "fy", "cx", "cy"))
    p = [(0.5 * (x1 + x2) - cx) / fx * z, (0.5 * (y1 + y2) - cy) / fy * z, z]
    r = 0.25 * ((x2 - x1) / fx * z + (y2 - y1) / fy * z)
    n = math.sqrt(sum(c * c for c in p)) or 1.0
    return [c + r * c / n for c in p], r


def geometric(pred: dict[str, Any], cam: dict[str, Any]) -> list[tuple[int, int]]:
    fruits = [o for o in pred["objects"] if o["class"] == "fruit" and o.get("depth")]
    s = {o["id"]: sphere(o, cam) for o in fruits}
    out = []
    for a, b in combinations(fruits, 2):
        (ca, ra), (cb, rb) = s[a["id"]], s[b["id"]]
        if math.dist(ca, cb) - ra - rb <= NEAR_MAX_M:
            out += [(a["id"], b["id"]), (b["id"], a["id"])]
    return out


def gt_mapped(pred: dict[str, Any], gt: dict[str, Any]) -> list[tuple[int, int]]:
    near = {(r["subject"], r["object"]) for r in gt["relations"] if r["predicate"] == "near"}
    fruits = [o for o in pred["objects"] if o["class"] == "fruit" and o.get("gt_id") is not None]
    return [(a["id"], b["id"]) for a in fruits for b in fruits
            if a["id"] != b["id"] and (a["gt_id"], b["gt_id"]) in near]


def with_near(pred: dict[str, Any], pairs: list[tuple[int, int]]) -> dict[str, Any]:
    s = copy.deepcopy(pred)
    s["relations"] = [r for r in s["relations"] if r["predicate"] != "near"]
    s["relations"] += [{"subject": i, "predicate": "near", "object": j, "score": 1.0} for i, j in pairs]
    return s


def main(path: str) -> int:
    rows: dict[str, list[dict[str, Any]]] = {}
    with open(path, encoding="utf-8") as f:
        records = [json.loads(line) for line in f if line.strip()]
    pairs = {"model": [0, 0], "geometric": [0, 0]}  # [pairs also in gt_mapped, pairs]
    n_gt = 0
    for rec in records:
        pred, gt = rec["scene"]["predicted"], rec["scene"]["ground_truth"]
        rp, ref, truth = Replanner(rec), rec["reference"], truth_ids(rec)
        if rec["config"]["label"] == records[0]["config"]["label"]:  # the planners share scenes
            fruit = {o["id"] for o in pred["objects"] if o["class"] == "fruit"}
            model = {(r["subject"], r["object"]) for r in pred["relations"] if r["predicate"] == "near"
                     and r["subject"] in fruit and r["object"] in fruit}
            truth_pairs = set(gt_mapped(pred, gt))
            n_gt += len(truth_pairs)
            for key, got in (("model", model), ("geometric", set(geometric(pred, gt["camera"])))):
                pairs[key][0] += len(got & truth_pairs)
                pairs[key][1] += len(got)
        row = {"task": ref["task"], "logged": agrees(decision_of(rec.get("plan")), ref, truth)}
        for name, scene in (("unchanged", pred), ("geometric", with_near(pred, geometric(pred, gt["camera"]))),
                            ("gt_mapped", with_near(pred, gt_mapped(pred, gt)))):
            row[name] = agrees(decision_of(rp.plan(rp.facts(scene), scene)), ref, truth)
        rows.setdefault(rec["config"]["label"], []).append(row)
    print("| planner | N | variant | decision | task | target | cooperation | decision by reference task |")
    print("|---|---|---|---|---|---|---|---|")
    for label, rs in rows.items():
        tasks = sorted({r["task"] for r in rs})
        for v in ("logged", "unchanged", "geometric", "gt_mapped"):
            cells = " | ".join(f"{sum(r[v][k] for r in rs) / len(rs):.2f}" for k in KEYS)
            by = ", ".join(f"{t} {sum(r[v]['decision'] for r in rs if r['task'] == t)}/"
                           f"{sum(r['task'] == t for r in rs)}" for t in tasks)
            print(f"| {label} | {len(rs)} | {v} | {cells} | {by} |")
    for key, (hit, n) in pairs.items():
        print(f"fruit-fruit near, {key} against gt_mapped: precision {hit / max(1, n):.2f}, "
              f"recall {hit / max(1, n_gt):.2f} ({hit} of {n} pairs, {n_gt} in gt_mapped)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
