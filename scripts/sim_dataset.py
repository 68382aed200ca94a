"""Render the simulated-canopy training set of the shipped ``sim-motifs`` model.

Usage: ``MUJOCO_GL=egl .venv/bin/python scripts/sim_dataset.py --out runs/sim [--scenes 240]
[--first-seed 900000] [--scenarios a,b,...]``

Scene k (0-based) uses seed ``first_seed + k`` (default 900000, far from the campaign's trial
seeds ``seed * 100000 + index`` for campaign seeds 0-8), cycles through every scenario (or the
ones ``--scenarios`` names, in the order given), and is
rendered the way a campaign renders it: two in three with the robot's arms in the scene
(``--arms robot`` with the embedded model), at 640x360, every third at 320x180 with the proxy
arms. Existing bundles are skipped, so an interrupted run resumes where it stopped. Only the
project's own simulator is used: no data from elsewhere.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="folder of scene bundles to write")
    ap.add_argument("--scenes", type=int, default=240)
    ap.add_argument("--first-seed", type=int, default=900000)
    ap.add_argument("--scenarios", default=None,
                    help="comma-separated scenario names to cycle through (default: every scenario, sorted)")
    args = ap.parse_args(argv)

    from agrilogic.sim.bundle import build_scene, write_bundle
    from agrilogic.sim.canopy import SCENARIOS, get_scenario
    from agrilogic.sim.robot_plan import load_arms
    from agrilogic.sim.situations import UnplantableDraw

    names = sorted(SCENARIOS) if args.scenarios is None else [n.strip() for n in args.scenarios.split(",") if n.strip()]
    unknown = [n for n in names if n not in SCENARIOS]
    if unknown or not names:  # before the robot model is loaded: a bad name costs nothing
        print(f"sim_dataset: error: unknown scenario(s) {', '.join(unknown) or '(none given)'}; "
              f"known: {', '.join(sorted(SCENARIOS))}", file=sys.stderr)
        return 2
    arms = load_arms(None, 0)
    out = Path(args.out)
    start = time.time()
    for k in range(args.scenes):
        seed, scenario = args.first_seed + k, names[k % len(names)]
        target = out / f"s{seed}"
        if (target / "scene.json").is_file() and (target / "rgb.png").is_file():
            continue
        small = k % 3 == 2
        width, height = (320, 180) if small else (640, 360)
        intended = get_scenario(scenario).intended
        scene = None
        for variant in range(16):  # the first variant whose labels match the scenario, as campaigns do
            if scene is not None:
                scene.close()
                scene = None
            try:
                scene = build_scene(seed, scenario, width, height, variant, arms="proxy" if small else "robot",
                                    robot=None if small else arms.mjcf)
            except UnplantableDraw:  # no room for the scenario's truss on this draw: the next, as a trial does
                continue
            if (scene.labels["task"], scene.labels["cooperation"]) == intended:
                break
        if scene is None:
            print(f"sim_dataset: error: seed {seed} {scenario}: no canopy variant could be planted", file=sys.stderr)
            return 2
        try:
            write_bundle(scene, target)
        finally:
            scene.close()
        print(f"[{k + 1}/{args.scenes}] {target} {scenario} {width}x{height} ({time.time() - start:.0f} s)",
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
