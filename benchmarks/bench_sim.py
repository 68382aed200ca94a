"""Benchmark the simulated greenhouse; prints a Markdown table.

1. Scene generation + one RGB-D render + ground truth at 640x360 (goal < 1 s): canopy,
   MJCF compile, offscreen context, RGB/depth/segmentation, full-mask passes, scene
   graph and reference labels, cold (a fresh model and context per seed).
2. Re-observation on a warm context (render + ground truth only).
3. Simulated execution of a two-primitive plan (push + approach) with the robot model
   (default: the embedded dual 7-DoF arms; ``--robot PATH`` for a URDF): the feasibility
   gate's screening, then servo tracking of its joint paths and the re-observation after
   the push. Simulated seconds vs wall seconds (goal: faster than real time). Seeds of
   ``ripe_leaf_occluded`` are tried in order until ``--runs`` plans pass the gate; the
   rejected ones are counted. The kinematic proxy runs the same plans for comparison.

Usage: MUJOCO_GL=egl python benchmarks/bench_sim.py [--seeds 5] [--runs 3] [--robot PATH]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from agrilogic.plan import Plan

os.environ.setdefault("MUJOCO_GL", "egl")


def _plan(labels: dict) -> Plan:
    """The reference cooperative plan on the first flexible occluder (agrilogic.sim.labels)."""
    from agrilogic.sim.labels import reference_plan

    return reference_plan("harvest", labels["target_id"], labels["flexible_occluders"][:1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--runs", type=int, default=3, help="executed (gate-accepted) plans")
    ap.add_argument("--max-tries", type=int, default=30, help="seeds tried for --runs")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=360)
    ap.add_argument("--robot", default=None, help="robot URDF (default: embedded model)")
    args = ap.parse_args()

    from agrilogic.sim.bundle import build_scene, generate_scene
    from agrilogic.sim.execute import execute_plan
    from agrilogic.sim.robot_plan import load_arms

    build_scene(0, "ripe_free", 64, 36).close()  # import + first-context warm-up
    cold, warm = [], []
    for seed in range(args.seeds):
        t0 = time.perf_counter()
        sim = build_scene(seed, "ripe_leaf_occluded", args.width, args.height)
        cold.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        sim.reobserve()
        warm.append(time.perf_counter() - t0)
        sim.close()

    arms = load_arms(args.robot)
    runs, proxy_runs, rejected, screen = [], [], 0, []
    for seed in range(args.max_tries):
        if len(runs) >= args.runs:
            break
        probe = generate_scene(seed, "ripe_leaf_occluded", args.width, args.height)
        variant, labels = int(probe.graph["sim"]["variant"]), probe.labels  # type: ignore[index]
        probe.close()
        if labels["task"] != "harvest" or not labels["flexible_occluders"]:
            continue
        sim = build_scene(seed, "ripe_leaf_occluded", args.width, args.height, variant,
                          arms="robot", robot=arms.mjcf)
        t0 = time.perf_counter()
        out = execute_plan(sim, _plan(sim.labels), gate=arms.gate)
        wall = time.perf_counter() - t0
        sim.close()
        if out.screening_ms is not None:
            screen.append(out.screening_ms / 1e3)
        if out.aborted:
            rejected += 1
            continue
        runs.append((wall, out.time_s, out.outcome, (out.screening_ms or 0.0) / 1e3))
        sim = build_scene(seed, "ripe_leaf_occluded", args.width, args.height, variant)
        t0 = time.perf_counter()
        pout = execute_plan(sim, _plan(sim.labels))
        proxy_runs.append((time.perf_counter() - t0, pout.time_s, pout.outcome))
        sim.close()

    def row(name: str, xs: list[float], goal: str) -> str:
        return (f"| {name} | {statistics.median(xs):.3f} | {min(xs):.3f} | {max(xs):.3f} "
                f"| {goal} |")

    print(f"Simulated greenhouse, {args.width}x{args.height}, {args.seeds} seeds "
          f"(ripe_leaf_occluded), {os.cpu_count()} CPUs, MUJOCO_GL={os.environ['MUJOCO_GL']}, "
          f"robot {arms.label}\n")
    print("| stage | median [s] | min [s] | max [s] | goal |")
    print("|---|---|---|---|---|")
    print(row("scene generation + RGB-D render + GT (cold)", cold, "< 1 s"))
    print(row("re-observation: render + GT (warm context)", warm, "-"))
    if screen:
        print(row("feasibility gate: screen push + approach", screen, "-"))
    if runs:
        print(row("robot push + approach, wall (gate + tracking + re-observation)",
                  [r[0] for r in runs], "< simulated time"))
        print(row("robot push + approach, simulated", [r[1] for r in runs], "-"))
        factor = statistics.median(s / w for w, s, _, _ in runs)
        outcomes = ", ".join(sorted({r[2] for r in runs}))
    if proxy_runs:
        print(row("proxy push + approach, wall", [r[0] for r in proxy_runs], "< simulated"))
        print(row("proxy push + approach, simulated", [r[1] for r in proxy_runs], "-"))
    if runs:
        print(f"\nRobot execution runs {factor:.1f}x faster than real time (median, "
              f"{len(runs)} executed plans; outcomes: {outcomes}); the gate rejected "
              f"{rejected} of the {rejected + len(runs)} plans tried.")
    else:
        print(f"\nNo plan passed the gate ({rejected} rejected).")
    if proxy_runs:
        pf = statistics.median(s / w for w, s, _ in proxy_runs)
        print(f"Proxy execution of the same plans: {pf:.1f}x faster than real time; "
              f"outcomes: {', '.join(sorted({r[2] for r in proxy_runs}))}.")


if __name__ == "__main__":
    main()
