"""``agrilogic sim ...``: make a scene bundle, execute a plan in it, look at a trial.

``add_sim_parser(subparsers)`` registers the ``sim`` command (light: imported at every start-up,
no MuJoCo, no numpy); the handlers, :mod:`agrilogic.sim.commands`, are imported when a ``sim``
sub-command runs.
"""

from __future__ import annotations

import argparse
from types import ModuleType

from agrilogic.cli.dispatch import Lazy
from agrilogic.cli.tilt_arg import AIM_CHOICES, AIM_HELP, tool_tilts
from agrilogic.cli.tilt_arg import HELP as TILTS_HELP


def _commands() -> ModuleType:
    # loaded on dispatch, so a command pays only for its own imports
    from agrilogic.sim import commands

    return commands


def add_sim_parser(
    subparsers: argparse._SubParsersAction[argparse.ArgumentParser],
) -> argparse.ArgumentParser:
    """Register ``sim scene|run|pixel-model|view`` on the main CLI's subparsers."""
    sim = subparsers.add_parser("sim", help="the simulated tomato greenhouse (MuJoCo)")
    sub = sim.add_subparsers(dest="sim_command", required=True)
    p = sub.add_parser("scene", help="generate a canopy and write a scene bundle")
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--scenario", default="ripe_leaf_occluded",
                   help="ripe_free, ripe_leaf_occluded, ripe_stem_occluded, dense_unripe, "
                        "dense_unripe_occluded, heavy_foliage, heavy_foliage_occluded, "
                        "nothing_to_do")
    p.add_argument("--out", required=True, help="bundle directory to write")
    p.add_argument("--width", type=int, default=1280)
    p.add_argument("--height", type=int, default=720)
    p.set_defaults(func=Lazy(_commands, "cmd_scene"))
    p = sub.add_parser("run", help="execute a plan in a scene bundle's simulation")
    p.add_argument("bundle", metavar="SCENE_BUNDLE")
    p.add_argument("plan", metavar="PLAN")
    p.add_argument("--json", action="store_true", help="print the outcome as JSON")
    p.add_argument("--no-record", action="store_true",
                   help="do not record overview frames into SCENE_BUNDLE/trial/")
    p.add_argument("--frame-every", type=float, default=0.1, metavar="SECONDS",
                   help="simulated seconds between recorded overview frames (default 0.1)")
    p.add_argument("--arms", choices=("robot", "proxy"), default="robot",
                   help="robot: the motion layer's robot model, plan screened by the "
                        "feasibility gate, joint paths tracked (default); proxy: the "
                        "kinematic fingertip proxy")
    p.add_argument("--robot", default=None, metavar="PATH",
                   help="robot URDF (default: $AGRILOGIC_ROBOT, else the embedded model)")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the feasibility gate's planner (default 0)")
    p.add_argument("--push-direction", choices=("clearing", "paper", "ranked"), default=None,
                   help="push geometry: clearing (the default under --loop single, motion/clearing.py), paper "
                        "(Eq. 27) or ranked (the default under --loop closed: by the calibrated predicted "
                        "clearance, edge starts first; the other arm pushes "
                        "when that is better)")
    p.add_argument("--tool-tilts", type=tool_tilts, default=None, metavar="DEG[,DEG]", help=TILTS_HELP)
    p.add_argument("--loop", choices=("single", "closed"), default="single",
                   help="single (default): the plan runs open loop; closed: after every push the scene is "
                        "rendered again and, while a leaf blocks the access rays from the approach pose, the "
                        "plan is revised (verified by clingo, screened by the gate) before the approach "
                        "(--arms robot only)")
    p.add_argument("--max-pushes", type=int, default=3, metavar="N",
                   help="closed loop: the most pushes, the planned one included (1..5, default 3)")
    p.add_argument("--at-max-pushes", choices=("stop", "approach", "withdraw"), default="stop",
                   help="closed loop, after --max-pushes pushes without a clear view, or when the gate finds "
                        "no feasible revision: stop (default) before the approach, approach anyway (the gate "
                        "screened it; the outcome says approached_uncleared), or withdraw the pushing arm along "
                        "its own paths first and then approach (the outcome says withdrawn)")
    p.add_argument("--aim", choices=AIM_CHOICES, default=None, help=AIM_HELP)
    p.add_argument("--scene", default=None, metavar="SCENE",
                   help="a perceived scene of the bundle's image (e.g. 'agrilogic sgg predict "
                        "BUNDLE/rgb.png'): the plan's ids refer to it; each object is placed from "
                        "the bundle's depth image and matched to the simulated part it shows "
                        "(IoU >= 0.5)")
    p.add_argument("--bag", default=None, metavar="OUT",
                   help="also write the trial as a ROS 2 recording (rosbag2, MCAP storage; a new folder): "
                        "colour, depth, camera info, /tf_static, /tf and /joint_states during execution, and "
                        "the decision topics of 'agrilogic bag plan' (docs/ros.md; needs the 'ros' extra)")
    p.add_argument("--depth-encoding", choices=("16UC1", "32FC1"), default="16UC1",
                   help="--bag's depth image: 16UC1 in mm (the RealSense convention, default) or 32FC1 in m")
    p.set_defaults(func=Lazy(_commands, "cmd_run"))
    p = sub.add_parser("pixel-model", help="train the pixel classifier of --pixel-objects on simulated frames",
                       description="Render every preset of the seeds FIRST..LAST-1 (the project's own simulated "
                                   "canopies), label each pixel with its organ (background, leaf, stem, pedicel, "
                                   "fruit by colour) and train the per-pixel classifier that --pixel-objects "
                                   "uses (perception/pixels; about 5 min on 2 cores with the defaults).")
    p.add_argument("out", metavar="MODEL", help="the model file to write (about 0.12 MB)")
    p.add_argument("--seeds", default="5000:5017", metavar="FIRST:LAST",
                   help="canopy seeds, LAST excluded (default 5000:5017: no campaign's seed)")
    p.add_argument("--steps", type=int, default=600, help="training steps of twelve 128-px crops (default 600)")
    p.add_argument("--train-seed", type=int, default=0, help="seed of the crops and initial weights (default 0)")
    p.add_argument("--width", type=int, default=640)
    p.add_argument("--height", type=int, default=360)
    p.set_defaults(func=Lazy(_commands, "cmd_pixel_model"))
    p = sub.add_parser("view", help="write a GIF of the bundle (and its last trial)")
    p.add_argument("bundle", metavar="SCENE_BUNDLE")
    p.add_argument("--out", default=None, help="GIF path (default SCENE_BUNDLE/view.gif)")
    p.set_defaults(func=Lazy(_commands, "cmd_view"))
    return sim
