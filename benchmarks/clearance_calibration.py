"""Calibrate the push's predicted clearance on logged pushes (motion/clearing.py CLEARANCE_CALIBRATION).

Reads ``execution.pushes`` of every campaign given (agrilogic/sim/push_loop.py) and, per direction
family and start (``edge``: beside the leaf's edge; ``blade``: inside the leaf's box, the ``*_blade``
and ``*_sweep`` candidates), fits the measured Δ visible fraction as gain × the gate's geometric
predicted clearance (least squares through the origin). A push logged by several campaigns (the same
trial, step, direction and visible fractions) counts once. Prints, as Markdown, per key: pushes,
pushes that moved the leaf more than 1 cm, the fitted gain, and the calibrated prediction against the
measured Δ visible fraction (mean error, mean absolute error), in sample and leave-one-trial-out
(each trial's pushes predicted by a gain fitted without that trial); then the dict to paste.

Usage: python benchmarks/clearance_calibration.py RUN_DIR [RUN_DIR ...]
"""

from __future__ import annotations

import collections
import json
import statistics
import sys
from pathlib import Path
from typing import Any

MOVED_M = 0.01  # a push "moved" its leaf when the leaf's geoms' centre moved more than this [m]


def key_of(direction: str) -> str:
    """``side_away_blade_long`` -> ``side_away_blade``; ``away_sweep`` -> ``away_blade``; ``up_long`` -> ``up``."""
    blade = "_blade" in direction or "_sweep" in direction
    base = direction
    for suffix in ("_long", "_sweep", "_blade"):
        base = base.replace(suffix, "")
    return f"{base}_blade" if blade else base


def pushes(runs: list[Path]) -> list[dict[str, Any]]:
    seen: set[tuple[Any, ...]] = set()
    out: list[dict[str, Any]] = []
    for run in runs:
        for line in (run / "trials.jsonl").open(encoding="utf-8"):
            if not line.strip():
                continue
            r = json.loads(line)
            for p in r["execution"].get("pushes") or []:
                if p.get("predicted_clearance") is None or p.get("visible_fraction_after") is None \
                        or p.get("visible_fraction_before") is None or not p.get("direction"):
                    continue
                ident = (r["trial_id"], r["seed"], p["index"], p["direction"], p["predicted_clearance"],
                         p["visible_fraction_before"], p["visible_fraction_after"])
                if ident in seen:
                    continue
                seen.add(ident)
                out.append({"trial": (r["trial_id"], r["seed"]), "key": key_of(p["direction"]),
                            "pred": float(p["predicted_clearance"]),
                            "meas": float(p["visible_fraction_after"]) - float(p["visible_fraction_before"]),
                            "moved": (p.get("occluder_displacement_m") or 0.0) > MOVED_M})
    return out


def gain(ps: list[dict[str, Any]]) -> float:
    """Least squares through the origin, floored at 0 (a push does not hide the target by design)."""
    den = sum(p["pred"] ** 2 for p in ps)
    return max(0.0, sum(p["pred"] * p["meas"] for p in ps) / den) if den > 0 else 0.0


def main(argv: list[str]) -> None:
    ps = pushes([Path(a) for a in argv])
    by: dict[str, list[dict[str, Any]]] = collections.defaultdict(list)
    for p in ps:
        by[p["key"]].append(p)
    print("| direction, start | pushes | moved > 1 cm | gain | measured Δ mean | error (pred − meas) mean | "
          "abs. error mean | leave-one-trial-out abs. error mean |")
    print("|---|---|---|---|---|---|---|---|")
    gains: dict[str, float] = {}
    for key in sorted(by):
        group = by[key]
        g = gains[key] = gain(group)
        err = [g * p["pred"] - p["meas"] for p in group]
        loo = [gain([q for q in group if q["trial"] != p["trial"]]) * p["pred"] - p["meas"] for p in group]
        print(f"| {key} | {len(group)} | {sum(p['moved'] for p in group)} | {g:.3f} | "
              f"{statistics.mean(p['meas'] for p in group):+.3f} | {statistics.mean(err):+.3f} | "
              f"{statistics.mean(abs(e) for e in err):.3f} | {statistics.mean(abs(e) for e in loo):.3f} |")
    print()
    print(f"{len(ps)} distinct pushes from {len(argv)} campaigns")
    print("CLEARANCE_CALIBRATION = {" + ", ".join(f'"{k}": {v:.2f}' for k, v in sorted(gains.items())) + "}")


if __name__ == "__main__":
    main(sys.argv[1:])
