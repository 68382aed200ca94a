"""What-if for the reference labels (issue #14): would another robot posture or another set of
tool tilts have kept a re-drawn canopy?

For each trial of a campaign whose reference decision had to be re-drawn
(``reference.redraws_infeasible`` > 0), the trial is observed again exactly as the campaign
observes it (agrilogic/eval/trial/observe.py: the same seed, scenario, image size, cart
placement and re-draws) with a robot whose torso is held at ``--torso`` and whose gate screens
``--tool-tilts``, and the script prints whether the first-drawn canopy then passes. The
camera stays where it is (the sim's D435i is fixed in B: the paper's sensor is mounted on the
work cart, Section 5), so a torso posture moves the arms and not the view.

    MUJOCO_GL=egl python benchmarks/reference_whatif.py runs/i14-rby1h-s1 \\
        --robot ../shared/robots/rby1a/model.urdf --squat-m 0.10

``--squat-m D`` is the torso posture that lowers the shoulders by D metres and keeps the upper
body upright (torso_1 = θ, torso_2 = -2θ, torso_3 = θ with 2·L·(1 - cos θ) = D, L = 0.35 m, the
RB-Y1's two torso links); ``--torso`` gives torso_0..5 [rad] directly. Nothing is written.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

TORSO_LINK_M = 0.35  # link_torso_1 -> torso_2 and link_torso_2 -> torso_3 (motion/embedded.py)


def squat_torso_rad(drop_m: float) -> tuple[float, ...]:
    """torso_0..5 [rad] that lower the shoulders by ``drop_m`` with the upper body upright."""
    theta = math.acos(1.0 - drop_m / (2.0 * TORSO_LINK_M))
    return (0.0, theta, -2.0 * theta, theta, 0.0, 0.0)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a campaign folder (trials.jsonl)")
    ap.add_argument("--robot", default=None, help="the URDF the campaign ran with (default: embedded)")
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--torso", default=None, help="torso_0..5 [rad], comma-separated")
    group.add_argument("--squat-m", type=float, default=None, help="lower the shoulders by this [m]")
    ap.add_argument("--tool-tilts", default=None, help="tilts [deg], comma-separated (default: the gate's)")
    ap.add_argument("--trials", default=None, help="pair ids (t0008,...); default: every re-drawn one")
    args = ap.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")

    import dataclasses

    from agrilogic.eval.trial.observe import observe
    from agrilogic.eval.trial.spec import TrialConfig, TrialSpec
    from agrilogic.sim.robot_exec import Arms
    from agrilogic.sim.robot_mjcf import build_robot_mjcf, urdf_text_for
    from motion.feasibility import FeasibilityGate
    from motion.gate_config import GateConfig
    from motion.robot import RobotConfig

    path = args.run / "trials.jsonl"
    if not path.is_file():
        print(f"error: {path}: no such campaign log", file=sys.stderr)
        return 2
    records = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    first_label = records[0]["config"]["label"]
    records = [r for r in records if r["config"]["label"] == first_label]
    wanted = set(args.trials.split(",")) if args.trials else None
    chosen = [r for r in records if (r["config"]["pair"] in wanted if wanted is not None
                                     else int(r["reference"].get("redraws_infeasible", 0)) > 0)]

    torso = (squat_torso_rad(args.squat_m) if args.squat_m is not None else
             tuple(float(v) for v in args.torso.split(",")) if args.torso else RobotConfig().torso_rad)
    gate_cfg = GateConfig(robot=RobotConfig(torso_rad=torso))
    if args.tool_tilts:
        gate_cfg = dataclasses.replace(gate_cfg, tool_tilts_deg=tuple(float(v) for v in args.tool_tilts.split(",")))
    gate = FeasibilityGate.create(robot=args.robot, config=gate_cfg)
    arms = Arms(gate, build_robot_mjcf(urdf_text_for(gate.robot.source), gate.robot.source, gate.robot.config))
    print(f"torso_rad {[round(v, 4) for v in torso]}, tool tilts {list(gate.config.tool_tilts_deg)}: "
          f"{len(chosen)} re-drawn trials of {len(records)}")
    kept = 0
    for r in chosen:
        c = r["config"]
        spec = TrialSpec(int(c["index"]), str(c["pair"]), int(r["seed"]), str(c["scenario"]))
        cfg = TrialConfig(width=int(c["width"]), height=int(c["height"]), robot=args.robot,
                          push_direction=str(c.get("push_direction") or "clearing"))
        scene = observe(spec, cfg, arms)
        labels = scene.labels
        first = int(labels["redraws_infeasible"]) == 0 and labels.get("reference_feasible") is True
        kept += first
        print(f"  {spec.pair_id} {spec.scenario}: {'kept' if first else 're-drawn'} "
              f"(re-drawn for the reference {labels['redraws_infeasible']}, "
              f"before {r['reference'].get('redraws_infeasible')}; stops tried {labels['placements_tried']})",
              flush=True)
        scene.close()
    print(f"first-drawn canopy kept: {kept} of {len(chosen)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
