"""Markdown tables of an ``agrilogic sgg eval --json`` file (e.g. the shipped model's ``eval.json``).

Usage: python benchmarks/sgg_tables.py EVAL_JSON

1. Object AP@0.5 per class and their mean, per mode that has detections (SGDet).
2. R@K, mR@K and ng-R@K (graph constraint off) per mode, the frequency-only baseline on the same
   objects, and the ceiling: the ground truth scored against itself at the same K, with each
   model figure as a share of the ceiling.
3. Per-predicate R@50 (graph constraint on) per mode, beside the ceiling's.
"""

from __future__ import annotations

import json
import sys
from typing import Any


def _pct(v: float | None) -> str:
    return "–" if v is None else f"{100 * v:.1f}"


def main(path: str) -> int:
    with open(path, encoding="utf-8") as f:
        ev: dict[str, Any] = json.load(f)
    model, base, ceil = ev["model"], ev.get("frequency_baseline", {}), ev["ceiling"]
    sg = model.get("sgdet")
    if sg is not None:
        classes = list(sg["detection_ap50"])
        print("| SGDet | " + " | ".join(classes) + " | mean |\n|---|" + "---:|" * (len(classes) + 1))
        print("| AP@0.5 | " + " | ".join(_pct(sg["detection_ap50"][c]) for c in classes)
              + f" | {_pct(sg['detection_map50'])} |\n")
    ks = ceil["config"]["ks"]
    cols = [f"R@{k}" for k in ks] + [f"mR@{k}" for k in ks] + [f"ng-R@{k}" for k in ks]
    print("| setting | " + " | ".join(cols) + " |\n|---|" + "---:|" * len(cols))

    def row(name: str, rep: dict[str, Any], share: bool = False) -> None:
        vals = []
        for key, field in (("relations", "recall"), ("relations", "mean_recall"),
                           ("relations_no_graph_constraint", "recall")):
            for k in ks:
                v = rep[key][field][str(k)]
                c = ceil[key][field][str(k)]
                vals.append(_pct(v) + (f" ({100 * v / c:.0f} %)" if share and c else ""))
        print(f"| {name} | " + " | ".join(vals) + " |")

    for mode in ("predcls", "sgcls", "sgdet"):
        if mode in model:
            row(f"{mode} (share of ceiling)", model[mode], share=True)
            if mode in base:
                row(f"{mode} frequency baseline", base[mode])
    row("ceiling (GT vs itself)", ceil)
    preds = list(ceil["relations"]["per_predicate"]["50"])
    print("\n| R@50 per predicate | " + " | ".join(preds) + " |\n|---|" + "---:|" * len(preds))
    for mode in ("predcls", "sgcls", "sgdet"):
        if mode in model:
            pp = model[mode]["relations"]["per_predicate"]["50"]
            print(f"| {mode} | " + " | ".join(_pct(pp[p]) for p in preds) + " |")
    pp = ceil["relations"]["per_predicate"]["50"]
    print("| ceiling | " + " | ".join(_pct(pp[p]) for p in preds) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
