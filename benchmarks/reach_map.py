"""Reach map (issue #14): where can an arm put its tool with the camera-facing orientation?

Prints, for each height z, one row per depth x and one column per lateral position y (B,
left +): ``#`` where inverse kinematics (Eq. 29) finds a self-collision-free solution for
the TCP with R_EE^B of Eq. (26) (the sim camera's optical axis), ``.`` where it does not;
no scene obstacles (motion/workspace.py:reach_map). It shows why a push's pre-contact pose
or an approach pose is out of reach, before any canopy is drawn.

    python benchmarks/reach_map.py --robot ../shared/robots/rby1a/model.urdf --side left
    python benchmarks/reach_map.py --robot ../shared/robots/rby1a/model.urdf --squat-m 0.10

``--squat-m``/``--torso`` hold the torso as benchmarks/reference_whatif.py does. Nothing is
written.
"""

from __future__ import annotations

import argparse
import sys

X_M = "0.35,0.40,0.45,0.50,0.55,0.60"
Y_M = "-0.2,-0.1,0.0,0.1,0.2,0.3"
Z_M = "0.85,0.90,0.95,1.00,1.05,1.15,1.25"


def render(hit: object, xs: tuple[float, ...], ys: tuple[float, ...], zs: tuple[float, ...],
           side: str) -> str:
    """The map as text: a header with the y columns, then one line per z with a block per x."""
    import numpy as np

    a = np.asarray(hit)
    head = f"{side} arm; columns y [m] = {', '.join(f'{y:g}' for y in ys)} in each x block"
    width = max(len(ys), 6) + 1
    lines = [head, "z [m]  " + "".join(f"x={x:g}".ljust(width) for x in xs)]
    for k, z in enumerate(zs):
        blocks = ["".join("#" if a[k, i, j] else "." for j in range(len(ys))).ljust(width)
                  for i in range(len(xs))]
        lines.append(f"{z:<6g} " + "".join(blocks))
    lines.append(f"reachable: {int(a.sum())} of {a.size} points")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default=None, help="a URDF (default: the embedded arms)")
    ap.add_argument("--side", choices=("left", "right", "both"), default="left")
    group = ap.add_mutually_exclusive_group()
    group.add_argument("--torso", default=None, help="torso_0..5 [rad], comma-separated")
    group.add_argument("--squat-m", type=float, default=None, help="lower the shoulders by this [m]")
    ap.add_argument("--x", default=X_M, help=f"depths x [m] (default {X_M})")
    ap.add_argument("--y", default=Y_M, help=f"lateral positions y [m], left + (default {Y_M})")
    ap.add_argument("--z", default=Z_M, help=f"heights z [m] (default {Z_M})")
    args = ap.parse_args(argv)

    from reference_whatif import _floats, squat_torso_rad

    from motion.errors import RobotModelError
    from motion.primitives import camera_facing_rotation
    from motion.robot import RobotConfig, load_robot
    from motion.workspace import reach_map

    try:
        xs, ys, zs = (_floats(v, n) for v, n in ((args.x, "--x"), (args.y, "--y"), (args.z, "--z")))
        if not (xs and ys and zs):
            raise ValueError("--x, --y and --z: give at least one number each")
        torso = (squat_torso_rad(args.squat_m) if args.squat_m is not None else
                 _floats(args.torso, "--torso") if args.torso else RobotConfig().torso_rad)
        if len(torso) != len(RobotConfig().torso_rad):
            raise ValueError(f"--torso: give {len(RobotConfig().torso_rad)} angles (torso_0..5), got {len(torso)}")
        robot = load_robot(args.robot, RobotConfig(torso_rad=torso))
    except (ValueError, RobotModelError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from agrilogic.sim.rig import T_BASE_CAMERA

    rot = camera_facing_rotation(T_BASE_CAMERA[:3, 2], roll_rad=0.0)
    print(f"robot {robot.name} ({robot.source}), torso_rad {[round(v, 4) for v in torso]}")
    for side in (("left", "right") if args.side == "both" else (args.side,)):
        print(render(reach_map(robot, side, rot, xs, ys, zs), xs, ys, zs, side), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
