"""The clearing push against the literal Eq. (27) push, side by side on the same scenes.

For seeds 0..N-1 of ``ripe_leaf_occluded`` (each generated with its label search), the
reference plan (push the reference flexible occluder with the secondary arm, α = 0.08 m,
then approach the target with the primary arm) is executed with the robot model under
each ``push_direction``. Reports, per direction: gate acceptance, success under the access
rule and under the old visible-fraction rule, safety risks, Δ visible fraction after the
push (median and quartiles of executed trials), whether a push pre-contact pose touched
the target (a ``collision_rigid`` on the target at ``push_precontact``), mirrored roles,
the clearing direction kept, and which robot links collide in ``self_collision``
rejections. A ``_fixed`` suffix (``paper_fixed``, ``clearing_fixed``) screens the
camera-facing tool orientation of Eq. (26) only (``--tool-tilts none``; the default
screens the tilted tools too, motion/tilt.py). ``clearing_centre`` is the clearing push started δ_pre
behind the occluder centre instead of on the target's view ray. ``--jsonl`` writes one line per (seed, direction).

Usage: MUJOCO_GL=egl python benchmarks/bench_push.py [--seeds 40] [--robot PATH]
       [--width 320 --height 180] [--jsonl out.jsonl]
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import json
import os
import statistics
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from agrilogic.plan import Plan

os.environ.setdefault("MUJOCO_GL", "egl")


def _plan(labels: dict) -> Plan:
    """The reference cooperative plan on the first flexible occluder (agrilogic.sim.labels)."""
    from agrilogic.sim.labels import reference_plan

    return reference_plan("harvest", labels["target_id"], labels["flexible_occluders"][:1])


def _q(xs: list[float]) -> str:
    if not xs:
        return "-"
    xs = sorted(xs)
    if len(xs) == 1:
        return f"{xs[0]:+.2f}"
    q1, med, q3 = statistics.quantiles(xs, n=4, method="inclusive")
    return f"{med:+.2f} [{q1:+.2f}, {q3:+.2f}]"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--height", type=int, default=180)
    ap.add_argument("--robot", default=None)
    ap.add_argument("--directions", default="paper,clearing")
    ap.add_argument("--jsonl", default=None)
    args = ap.parse_args()

    from agrilogic.sim.bundle import build_scene, generate_scene
    from agrilogic.sim.executable import look_scene
    from agrilogic.sim.execute import execute_plan
    from agrilogic.sim.robot_plan import load_arms

    arms = load_arms(args.robot)
    directions = args.directions.split(",")
    rows: list[dict] = []
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        probe = generate_scene(seed, "ripe_leaf_occluded", args.width, args.height)
        variant, labels = int(probe.graph["sim"]["variant"]), probe.labels
        probe.close()
        if not labels.get("cooperation"):
            continue
        plan = _plan(labels)
        for direction in directions:
            gate = dataclasses.replace(arms.gate, seed=seed, config=dataclasses.replace(
                arms.gate.config, push_direction=direction.split("_")[0],
                sweep_from_view_ray=not direction.endswith("_centre"),
                tool_tilts_deg=() if "_fixed" in direction else arms.gate.config.tool_tilts_deg))
            sim = build_scene(seed, "ripe_leaf_occluded", args.width, args.height, variant,
                              arms="robot", robot=arms.mjcf)
            report = gate.screen_plan(plan, look_scene(sim.graph))
            out = execute_plan(sim, plan, gate=gate)
            sim.close()
            push = report.actions[0]
            touched = any(v.code == "collision_rigid" and labels["target_id"] in v.objects
                          and "pre-contact" in v.message for v in push.violations)
            vb, va = out.visible_fraction_before, out.visible_fraction_after
            row = {"seed": seed, "direction": direction, "accepted": report.feasible,
                   "outcome": out.outcome, "success": out.success,
                   "success_old_rule": out.success_visible_fraction_rule,
                   "safety_risk": out.safety_risk, "vis_before": vb, "vis_after": va,
                   "dvis": None if va is None or vb is None else round(va - vb, 4),
                   "access": None if out.access is None else out.access.to_json(),
                   "mirrored": report.mirrored, "kept": push.push_candidate,
                   "tried": push.push_candidates_tried, "precontact_touches_target": touched,
                   "codes": sorted({v.code for v in report.violations if v.is_error}),
                   # which robot links collide (the gate's detail "link x other")
                   "self_collision_links": sorted({v.detail for v in report.violations
                                                   if v.code == "self_collision" and v.detail})}
            rows.append(row)
            print(json.dumps(row), flush=True)
    if args.jsonl:
        with open(args.jsonl, "w", encoding="utf-8") as fh:
            for r in rows:
                fh.write(json.dumps(r) + "\n")
    print("\n| push | scenes | gate accepted | success (access rule) | success (old rule) "
          "| safety risk | Δvis median [q1, q3] | pre-contact touches target | mirrored |")
    print("|---|---|---|---|---|---|---|---|---|")
    for d in directions:
        rs = [r for r in rows if r["direction"] == d]
        dv = [r["dvis"] for r in rs if r["dvis"] is not None]
        print(f"| {d} | {len(rs)} | {sum(r['accepted'] for r in rs)} | "
              f"{sum(bool(r['success']) for r in rs)} | "
              f"{sum(bool(r['success_old_rule']) for r in rs)} | "
              f"{sum(r['safety_risk'] for r in rs)} | {_q(dv)} | "
              f"{sum(r['precontact_touches_target'] for r in rs)} | "
              f"{sum(r['mirrored'] for r in rs)} |")
    for d in directions:
        pairs = collections.Counter(p for r in rows if r["direction"] == d
                                    for p in r["self_collision_links"])
        codes = collections.Counter(c for r in rows if r["direction"] == d for c in r["codes"])
        kept = collections.Counter(r["kept"] for r in rows if r["direction"] == d and r["accepted"])
        print(f"\n{d}: rejections {dict(codes)}; kept {dict(kept)}; "
              f"self-collision link pairs {dict(pairs)}")


if __name__ == "__main__":
    main()
