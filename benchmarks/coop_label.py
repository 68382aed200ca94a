"""Cooperative references whose approach alone would have had access, before and after the
access label (agrilogic/sim/labels.py, asp/reference.lp).

Every trial of a campaign's plan (``--trials``, ``--seed``, the paper mix) is drawn exactly as
the campaign draws it (agrilogic/eval/trial/observe.py: re-draws and cart stops, the motion
gate of ``--robot``, the embedded arm by default), and its reference labels are written, one
JSON line per trial, to ``--out`` (resumable: trials already there are skipped).

* ``--mode before``: the occlusion label (a leaf occluding the target is cooperative) and the
  leaves planted where they hung before it (agrilogic/sim/situations.py: 0.09-0.13 m in front
  of the organ, 0.7-1.2 radii aside); the approach-alone ray test is still run and recorded.
* ``--mode after``: the access label and today's planting.

``--summary A.jsonl B.jsonl`` prints one line per file: cooperative references, and of those on
a fruit the ones whose approach alone had access (all 9 access rays clear; a leaf target, prune,
is reached, not looked at, and keeps the occlusion reading), plus the draws.

    MUJOCO_GL=egl nice python benchmarks/coop_label.py --trials 100 --seed 13 --mode before \\
        --out runs/coop-label/before.jsonl
    MUJOCO_GL=egl nice python benchmarks/coop_label.py --trials 100 --seed 13 --mode after \\
        --out runs/coop-label/after.jsonl
    python benchmarks/coop_label.py --summary runs/coop-label/before.jsonl runs/coop-label/after.jsonl
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

OLD_STANDOFF_M, OLD_LATERAL_RADII = (0.09, 0.13), (0.7, 1.2)


def _before() -> None:
    """The label and planting before the access label (patched in this process only)."""
    from agrilogic.sim import bundle, labels, situations

    situations.LEAF_STANDOFF_M, situations.LEAF_LATERAL_RADII = OLD_STANDOFF_M, OLD_LATERAL_RADII

    def occlusion_labels(graph: Any, canopy: Any, sheet: Any, gate: Any, access: Any = None) -> Any:
        lab = labels.reference_labels(graph, canopy, sheet, gate)  # no ray test: the occlusion label
        check = (access or {}).get(lab["target_id"])
        lab["approach_access"] = None if check is None else check.to_json()
        return lab

    bundle.reference_labels = occlusion_labels  # type: ignore[assignment]


def _summary(paths: list[Path]) -> int:
    for path in paths:
        rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
        coop = [r for r in rows if r["cooperation"]]
        fruit = [r for r in coop if r.get("approach_access") is not None]  # a leaf target is not ray-tested
        clear = [r for r in fruit if r["approach_access"]["clear"]]
        print(f"{path}: {len(rows)} trials, label {sorted({r['cooperation_rule'] for r in rows})}: "
              f"{len(coop)} cooperative references ({len(coop) - len(fruit)} on a leaf, prune), "
              f"{len(clear)} of the {len(fruit)} on a fruit with access by the approach alone; "
              f"{sum(not r['matches_scenario'] for r in rows)} not matching their scenario; "
              f"{sum(r['redraws_infeasible'] == 0 for r in rows)} first-drawn references feasible; "
              f"{sum(r['seconds'] for r in rows):.0f} s")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=100)
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--mode", choices=("before", "after"), default="after")
    ap.add_argument("--robot", default=None, help="a URDF (default: the embedded arm)")
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=180)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--summary", type=Path, nargs="+", default=None)
    args = ap.parse_args(argv)
    if args.summary:
        return _summary(args.summary)
    if args.out is None:
        print("error: --out is required", file=sys.stderr)
        return 2
    os.environ.setdefault("MUJOCO_GL", "egl")
    if args.mode == "before":
        _before()
    from agrilogic.eval.campaign.definition import plan_trials
    from agrilogic.eval.trial.observe import observe
    from agrilogic.eval.trial.resources import robot_arms
    from agrilogic.eval.trial.spec import TrialConfig

    args.out.parent.mkdir(parents=True, exist_ok=True)
    done = {json.loads(line)["pair"] for line in args.out.read_text().splitlines() if line.strip()} \
        if args.out.is_file() else set()
    cfg = TrialConfig(width=args.width, height=args.height, arms="robot", robot=args.robot)
    arms = robot_arms(args.robot, cfg.push_direction, cfg.tool_tilts_deg)
    for spec in plan_trials(args.trials, "paper", args.seed):
        if spec.pair_id in done:
            continue
        t0 = time.perf_counter()
        scene = observe(spec, cfg, arms)
        lab = scene.labels
        row = {"pair": spec.pair_id, "scenario": spec.scenario, "mode": args.mode, "task": lab["task"],
               "cooperation": bool(lab["cooperation"]),
               "cooperation_rule": lab.get("cooperation_rule", "occlusion"),
               "cooperation_occlusion": lab.get("cooperation_occlusion"),
               "approach_access": lab.get("approach_access"), "target_id": lab["target_id"],
               "matches_scenario": bool(lab["matches_scenario"]), "redraws": int(lab["redraws"]),
               "redraws_infeasible": int(lab["redraws_infeasible"]),
               "reference_feasible": lab.get("reference_feasible"),
               "seconds": round(time.perf_counter() - t0, 2)}
        scene.close()
        with open(args.out, "a", encoding="utf-8") as fh:
            fh.write(json.dumps(row) + "\n")
        print(f"{spec.pair_id} {spec.scenario}: cooperation {row['cooperation']} "
              f"approach alone {row['approach_access']}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
