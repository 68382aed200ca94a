"""The motion gate as the command line sets it up (``--robot``, ``--motion-seed``,
``--tool-tilts``), for
``plan --feasibility``, ``check --feasibility`` and ``agrilogic motion``.

This module imports the motion layer (numpy, the robot model); the verifier's commands load it
only when ``--feasibility`` is given.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from agrilogic.errors import InputError
from agrilogic.planners.base import FeasibilityCallback
from motion.feasibility import FeasibilityGate

#: The motion layer's seeds feed OMPL's unsigned 32-bit RNG seed.
SEED_MAX = 2**32 - 1


def gate_from_args(args: argparse.Namespace) -> FeasibilityGate:
    """The gate of ``--robot`` and ``--motion-seed``; raises InputError for a seed outside [0, SEED_MAX]."""
    if not 0 <= args.motion_seed <= SEED_MAX:
        raise InputError("--motion-seed", f"must be an integer in [0, {SEED_MAX}], got {args.motion_seed}")
    tilts = getattr(args, "tool_tilts", None)
    extra = {} if tilts is None else {"tool_tilts_deg": tilts}
    return FeasibilityGate.create(robot=args.robot, seed=args.motion_seed, **extra)


def feasibility_callback(args: argparse.Namespace) -> FeasibilityCallback:
    """The motion gate as a (plan, scene) -> violations callback, depth images resolved beside the scene."""
    return gate_from_args(args).as_callback(scene_dir=Path(args.scene).resolve().parent)
