"""``agrilogic bag info|plan``: ROS 2 recordings in, audited decisions out as a recording.

``add_bag_parser(subparsers)`` registers the command (light: imported at every start-up, no
rosbags, no torch); the handlers, :mod:`agrilogic.ros.commands`, load when a ``bag`` sub-command runs.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from types import ModuleType

from agrilogic.cli.dispatch import Lazy
from agrilogic.planners.base import PLANNER_NAMES
from agrilogic.ros.matching import DEFAULT_TOLERANCE_S

EPILOG = ("Exit codes: 0 done, 1 (plan: never; the verdicts are in OUT), 2 unusable input (one line naming the "
          "topic or file), 3 internal error, 130 interrupted (bag plan keeps OUT.partial/ for the next run).")


def _commands() -> ModuleType:
    # loaded on dispatch, so a command pays only for its own imports
    from agrilogic.ros import commands

    return commands


def _topics(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("input topics (default: found by type, then by the usual RealSense names)")
    g.add_argument("--rgb", metavar="TOPIC", help="colour image (sensor_msgs/Image or CompressedImage)")
    g.add_argument("--depth", metavar="TOPIC", help="depth image aligned to colour (16UC1/mono16 mm, 32FC1 m, "
                                                   "or a 16-bit PNG CompressedImage)")
    g.add_argument("--camera-info", metavar="TOPIC", help="the colour camera's sensor_msgs/CameraInfo")


def add_bag_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser],
                   add_plan_options: Callable[[argparse.ArgumentParser], None]) -> argparse.ArgumentParser:
    """Register ``bag info|plan``; ``add_plan_options`` adds the options ``agrilogic plan`` has
    (rules, gates, planner, motion: agrilogic/cli/parser.py), so both commands take the same ones."""
    bag = subparsers.add_parser("bag", help="ROS 2 recordings (rosbag2 / MCAP): inspect one, plan on every frame",
                                description="Read a rosbag2 (MCAP or sqlite3) or ROS 1 recording of an RGB-D "
                                            "camera; write every decision back as a ROS 2 recording "
                                            "(docs/ros.md). Needs the 'ros' extra.", epilog=EPILOG)
    sub = bag.add_subparsers(dest="bag_command", metavar="COMMAND", required=True)
    p = sub.add_parser("info", help="topics, types, counts, time span, and the input topics bag plan would use",
                       epilog=EPILOG)
    p.add_argument("bag", metavar="BAG", help="a rosbag2 folder, a .mcap or .db3 file, or a ROS 1 .bag")
    _topics(p)
    p.add_argument("--json", action="store_true", help="print as JSON")
    p.set_defaults(func=Lazy(_commands, "cmd_bag_info"))

    p = sub.add_parser("plan", help="plan on the recording's frames; write the decisions as a ROS 2 recording",
                       description="For each selected colour frame (with its depth image and camera info, "
                                   "matched by header stamp): scene-graph prediction, FACTs, plan, verification "
                                   "and, with --feasibility/--robot, motion screening. OUT is a rosbag2 "
                                   "recording (MCAP storage) with the decision topics (docs/ros.md) and "
                                   "OUT/frames.jsonl, one line per frame.", epilog=EPILOG)
    p.add_argument("bag", metavar="BAG", help="a rosbag2 folder, a .mcap or .db3 file, or a ROS 1 .bag")
    p.add_argument("--out", required=True, metavar="OUT", help="the recording to write (a new folder)")
    _topics(p)
    p.add_argument("--depth-camera-info", metavar="TOPIC",
                   help="the depth image's own CameraInfo: lets a depth image of another size than the colour "
                        "image be re-sampled onto it (both sharing one optical centre)")
    sel = p.add_argument_group("frames (default: every colour frame)")
    sel.add_argument("--at", type=float, action="append", metavar="SECONDS",
                     help="the colour frame nearest this time from the recording's start (repeatable)")
    sel.add_argument("--every", type=int, metavar="N", help="every N-th colour frame (the first, N+1-th, ...)")
    sel.add_argument("--tolerance", type=float, default=DEFAULT_TOLERANCE_S, metavar="S",
                     help=f"largest stamp difference between a colour frame and its depth image / camera info "
                          f"[s] (default {DEFAULT_TOLERANCE_S:g}, half a frame at 30 Hz)")
    p.add_argument("--checkpoint", default=None, metavar="MODEL",
                   help="scene-graph model folder or name (default: the shipped sim-motifs)")
    p.add_argument("--relations", choices=("learned", "geometric", "fused"), default="fused",
                   help="where the relations come from: fused (default: the model's head and the frame's aligned "
                        "depth image, calibrated on validation trials, as sgg predict with a depth image), "
                        "learned (the head alone, RGB only) or geometric (boxes and depth alone)")
    p.add_argument("--copy-inputs", action="store_true",
                   help="copy every topic of BAG into OUT, so one file replays everything")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--threads", type=int, default=None, metavar="N",
                   help="torch CPU threads for the scene-graph model (default: torch's choice, one per core; "
                        "on a busy machine 1 wastes less CPU)")
    p.add_argument("--planner", choices=PLANNER_NAMES, default="rules", help="rules: Algorithm 1 (default)")
    add_plan_options(p)
    # the scenes come from the model, as with 'sgg predict': its own operating point unless --tau-det is given
    p.set_defaults(tau_det=None, func=Lazy(_commands, "cmd_bag_plan"))
    for action in p._actions:  # argparse keeps no public handle on an added option's help
        if action.dest == "tau_det":
            action.help = "admission gate: drop objects with score below S (default: the model's operating point)"
    return bag
