"""Decisions from pixels against decisions from the ground truth, trial by trial.

Usage: python benchmarks/sgg_decisions.py SGG_RUN GT_RUN

SGG_RUN and GT_RUN are two campaigns with the same seed, mix and planners, one with
``--perception sgg`` (the model's graph from the rendered image) and one with ``--perception gt``.
For every trial and planner the decision (task, target, cooperation) planned on the model's graph
is compared with the one planned on the ground truth; the predicted target is mapped to the
ground-truth object it shows (``gt_id``, IoU >= 0.5). Prints agreement per planner, with the
disagreeing trials listed, and each run's execution success (ASR) with counts.
"""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path
from typing import Any

from agrilogic.eval.records.log import truth_ids, truth_target


def _records(run: Path) -> dict[tuple[str, str], dict[str, Any]]:
    out = {}
    for line in (run / "trials.jsonl").read_text(encoding="utf-8").splitlines():
        if line.strip():
            rec = json.loads(line)
            label = rec["config"].get("label", rec["config"]["planner"])
            out[(str(rec["seed"]), label)] = rec
    return out


def _decision(rec: dict[str, Any]) -> tuple[str, str | None, bool] | None:
    plan = rec.get("plan")
    if plan is None:
        return None
    # the target as the ground truth names it (a false detection: "false:ID"), as the campaign log reads it
    target = truth_target(plan.get("target_id"), truth_ids(rec))
    return str(plan["task"]), target, bool(plan["cooperation"])


def main(argv: list[str]) -> int:
    sgg, gt = _records(Path(argv[0])), _records(Path(argv[1]))
    agree: dict[str, list[int]] = defaultdict(lambda: [0, 0])
    parts: dict[str, list[int]] = defaultdict(lambda: [0, 0, 0])  # task, target, cooperation agree
    misses: dict[str, list[str]] = defaultdict(list)
    success: dict[tuple[str, str], list[int]] = defaultdict(lambda: [0, 0])
    for key, rec in sgg.items():
        label = key[1]
        for name, recs in (("sgg", sgg), ("gt", gt)):
            r = recs.get(key)
            if r is not None:
                success[(name, label)][1] += 1
                success[(name, label)][0] += int(bool((r.get("execution") or {}).get("success")))
        if key not in gt:
            continue
        a, b = _decision(rec), _decision(gt[key])
        agree[label][1] += 1
        if a is not None and b is not None:
            for k in range(3):
                parts[label][k] += int(a[k] == b[k])
        if a == b and a is not None:
            agree[label][0] += 1
        else:
            misses[label].append(f"seed {key[0]} ({rec['scene']['scene_id']}): sgg {a} vs gt {b}")
    print("| planner | decision agreement | task | target | cooperation | ASR sgg | ASR gt |\n"
          "|---|---:|---:|---:|---:|---:|---:|")
    for label, (n_ok, n) in sorted(agree.items()):
        s_ok, s_n = success[("sgg", label)]
        g_ok, g_n = success[("gt", label)]
        task, target, coop = parts[label]
        print(f"| {label} | {n_ok / n:.2f} ({n_ok}/{n}) | {task}/{n} | {target}/{n} | {coop}/{n} | "
              f"{s_ok / s_n:.2f} ({s_ok}/{s_n}) | {g_ok / g_n:.2f} ({g_ok}/{g_n}) |")
    for label, lines in sorted(misses.items()):
        print(f"\n{label}: {len(lines)} disagreements")
        for line in lines:
            print("  " + line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
