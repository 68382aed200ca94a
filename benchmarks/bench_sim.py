"""Benchmark the simulated greenhouse; prints a Markdown table.

1. Scene generation + one RGB-D render + ground truth at 640x360 (goal < 1 s): canopy,
   MJCF compile, offscreen context, RGB/depth/segmentation, full-mask passes, scene
   graph and reference labels, cold (a fresh model and context per seed).
2. Re-observation on a warm context (render + ground truth only).
3. Simulated execution of a two-primitive plan (push + approach, with the
   re-observation after the push): simulated seconds vs wall seconds (goal: faster
   than real time).

Usage: MUJOCO_GL=egl python benchmarks/bench_sim.py [--seeds 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=360)
    args = ap.parse_args()

    from agrilogic.sim.bundle import build_scene
    from agrilogic.sim.execute import execute_plan

    build_scene(0, "ripe_free", 64, 36).close()  # import + first-context warm-up
    cold, warm, runs = [], [], []
    for seed in range(args.seeds):
        t0 = time.perf_counter()
        sim = build_scene(seed, "ripe_leaf_occluded", args.width, args.height)
        cold.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        sim.reobserve()
        warm.append(time.perf_counter() - t0)
        lab = sim.labels
        occ = lab["flexible_occluders"]
        if lab["task"] == "harvest" and occ:
            plan = {"task": "harvest", "target_id": lab["target_id"], "cooperation": True,
                    "actions": [{"primitive": "push", "arm": "secondary",
                                 "object_id": occ[0], "displacement": 0.08},
                                {"primitive": "approach", "arm": "primary",
                                 "object_id": lab["target_id"]}]}
            t0 = time.perf_counter()
            out = execute_plan(sim, plan)
            runs.append((time.perf_counter() - t0, out.time_s, out.outcome))
        sim.close()

    def row(name: str, xs: list[float], goal: str) -> str:
        return (f"| {name} | {statistics.median(xs):.3f} | {min(xs):.3f} | {max(xs):.3f} "
                f"| {goal} |")

    print(f"Simulated greenhouse, {args.width}x{args.height}, {args.seeds} seeds "
          f"(ripe_leaf_occluded), {os.cpu_count()} CPUs, MUJOCO_GL={os.environ['MUJOCO_GL']}\n")
    print("| stage | median [s] | min [s] | max [s] | goal |")
    print("|---|---|---|---|---|")
    print(row("scene generation + RGB-D render + GT (cold)", cold, "< 1 s"))
    print(row("re-observation: render + GT (warm context)", warm, "-"))
    if runs:
        walls = [r[0] for r in runs]
        sims = [r[1] for r in runs]
        print(row("push + approach execution, wall", walls, "< simulated time"))
        print(row("push + approach execution, simulated", sims, "-"))
        factor = statistics.median(s / w for w, s, _ in runs)
        outcomes = ", ".join(sorted({o for _, _, o in runs}))
        print(f"\nExecution runs {factor:.1f}x faster than real time (median); "
              f"outcomes: {outcomes}.")


if __name__ == "__main__":
    main()
