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
# torso_2 = -2θ stays above its lower limit, -2.618 rad (motion/embedded.py): θ <= 1.309 rad
SQUAT_MAX_M = 2.0 * TORSO_LINK_M * (1.0 - math.cos(2.618 / 2.0))


def squat_torso_rad(drop_m: float) -> tuple[float, ...]:
    """torso_0..5 [rad] that lower the shoulders by ``drop_m`` with the upper body upright.

    Raises:
        ValueError: ``drop_m`` outside [0, SQUAT_MAX_M] (torso_2's limit, -2.618 rad)."""
    if not 0.0 <= drop_m <= SQUAT_MAX_M:
        raise ValueError(f"--squat-m must be in [0, {SQUAT_MAX_M:.3f}] m, got {drop_m:g}")
    theta = math.acos(1.0 - drop_m / (2.0 * TORSO_LINK_M))
    return (0.0, theta, -2.0 * theta, theta, 0.0, 0.0)


def _floats(text: str, what: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise ValueError(f"{what}: expected comma-separated numbers, got {text!r}") from None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a campaign folder (trials.jsonl)")
    ap.add_argument("--robot", default=None, help="the URDF the campaign ran with (default: embedded)")
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--torso", default=None, help="torso_0..5 [rad], comma-separated")
    group.add_argument("--squat-m", type=float, default=None, help="lower the shoulders by this [m]")
    ap.add_argument("--tool-tilts", default=None,
                    help="tilts [deg], comma-separated (default: the campaign's, from its records)")
    ap.add_argument("--trials", default=None, help="pair ids (t0008,...); default: every re-drawn one")
    args = ap.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")

    import dataclasses

    from agrilogic.errors import InputError
    from agrilogic.eval.trial.observe import observe
    from agrilogic.eval.trial.spec import TrialConfig, TrialSpec
    from agrilogic.sim.robot_plan import load_arms
    from motion.gate_config import MotionGateConfig
    from motion.robot import RobotConfig

    path = args.run / "trials.jsonl"
    try:
        records = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
        if not records:
            raise ValueError(f"{path}: no trial records")
        torso = (squat_torso_rad(args.squat_m) if args.squat_m is not None else
                 _floats(args.torso, "--torso") if args.torso else RobotConfig().torso_rad)
        if len(torso) != len(RobotConfig().torso_rad):
            raise ValueError(f"--torso: give {len(RobotConfig().torso_rad)} angles (torso_0..5), got {len(torso)}")
        first = records[0]["config"]
        tilts = (_floats(args.tool_tilts, "--tool-tilts") if args.tool_tilts else
                 tuple(first.get("tool_tilts_deg") or MotionGateConfig().tool_tilts_deg))
        # the gate as the campaign set it up (agrilogic/eval/trial/resources.py:robot_arms)
        gate_cfg = dataclasses.replace(MotionGateConfig(robot=RobotConfig(torso_rad=torso)),
                                       push_direction=str(first.get("push_direction") or "clearing"),
                                       tool_tilts_deg=tilts)
        arms = load_arms(args.robot, 0, gate_cfg)
    except (OSError, ValueError, KeyError, InputError) as exc:  # a bad run folder, option or robot
        print(f"error: {exc}", file=sys.stderr)
        return 2
    records = [r for r in records if r["config"]["label"] == first["label"]]
    wanted = set(args.trials.split(",")) if args.trials else None
    chosen = [r for r in records if (r["config"]["pair"] in wanted if wanted is not None
                                     else int(r["reference"].get("redraws_infeasible", 0)) > 0)]
    print(f"torso_rad {[round(v, 4) for v in torso]}, tool tilts {list(tilts)}, push "
          f"{gate_cfg.push_direction}: {len(chosen)} re-drawn trials of {len(records)}")
    kept = 0
    for r in chosen:
        c = r["config"]
        spec = TrialSpec(int(c["index"]), str(c["pair"]), int(r["seed"]), str(c["scenario"]))
        cfg = TrialConfig(width=int(c["width"]), height=int(c["height"]), robot=args.robot,
                          push_direction=gate_cfg.push_direction, tool_tilts_deg=tilts)
        scene = observe(spec, cfg, arms)
        labels = scene.labels
        ok = int(labels["redraws_infeasible"]) == 0 and labels.get("reference_feasible") is True
        kept += ok
        print(f"  {spec.pair_id} {spec.scenario}: {'kept' if ok else 're-drawn'} "
              f"(re-drawn for the reference {labels['redraws_infeasible']}, "
              f"before {r['reference'].get('redraws_infeasible')}; stops tried {labels['placements_tried']})",
              flush=True)
        scene.close()
    print(f"first-drawn canopy kept: {kept} of {len(chosen)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
