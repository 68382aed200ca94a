"""The feasibility gate's settings (:class:`MotionGateConfig`), each with its unit and the paper's default."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from motion.camera import D435I_1280X720, Intrinsics
from motion.clearing import PUSH_DIRECTIONS
from motion.collision import SAFETY_MARGIN_M
from motion.ik import IKConfig
from motion.planning import PlanningConfig
from motion.primitives import ALPHA_M, DELTA_APP_M, PRECONTACT_M
from motion.robot import RobotConfig
from motion.tilt import TOOL_TILTS_DEG, orientation_named


@dataclass(frozen=True)
class MotionGateConfig:
    """Every setting of the gate, with its unit; defaults follow the paper and the RB-Y1.

    Attributes:
        delta_app_m: Δ_app of Eq. (26) [m].
        default_displacement_m: α of Eq. (28) when a push gives no ``displacement`` [m].
        precontact_m: pre-contact stand-off behind the occluder centre [m].
        safety_margin_m: inflation of every rigid plant shape [m].
        segment_step_m: sample spacing on a straight push segment [m].
        roll_rad: roll of the camera-facing TCP orientation about the optical axis.
        mirror_roles: when the plan is infeasible with ``robot.primary_side`` as the
            primary arm, screen it again with the roles swapped (the plan JSON is
            unchanged; the report says which physical arm did what).
        push_direction: ``clearing`` (default: out of the line of sight, motion/clearing.py)
            or ``paper`` (the literal Eq. 27 direction, kept to reproduce the paper).
        sweep_from_view_ray: clearing push only: when no direction started δ_pre behind the
            occluder centre is feasible, try them swept from the target's view ray at the
            occluder's depth (motion/clearing.py).
        avoid_pushed_leaf: clearing push only: the pushing arm's path to an edge start
            (beside the leaf) goes around the leaf it pushes instead of through it, so the
            leaf is not dragged on the way in (motion/push.py).
        tool_tilts_deg: when an approach or a push direction is infeasible with the
            camera-facing orientation R_EE^B of Eq. (26), the tool-axis tilts [deg]
            screened next, each towards four sides (motion/tilt.py); a tilted approach may
            not look through more leaves than the camera-facing one. ``()`` screens only
            R_EE^B, as the paper does.
        approach_orientations: when given, an approach screens exactly these orientations
            (``camera``, ``tilt15_below`` ..., names of motion/tilt.py), in this order, and keeps
            the first feasible one: the closed loop's aim at a target whose view is blocked
            (agrilogic/sim/aim.py). ``()``: the order of ``tool_tilts_deg`` above.
        intrinsics: camera intrinsics used when the scene's camera block omits them.
        tried_pushes: (object id, push candidate name) pairs already executed in this trial
            (the closed loop's revisions, agrilogic/sim/push_loop.py): a push of that object
            screens those directions, with their start and length variants, after every other one.
        clearing_pusher: ``ranked`` only: when a push the gate keeps is predicted not to clear the
            view (motion/clearing.py ``predicted_to_clear``; a direction family in
            ``tried_pushes`` never is), the plan is screened again with the other arm as pusher
            (roles swapped, also with ``mirror_roles`` off) and that screening is kept where it is
            feasible and its pushes are predicted to clear more (motion/feasibility.py).
    """

    delta_app_m: float = DELTA_APP_M
    default_displacement_m: float = ALPHA_M
    precontact_m: float = PRECONTACT_M
    safety_margin_m: float = SAFETY_MARGIN_M
    segment_step_m: float = 0.01
    roll_rad: float = 0.0
    push_direction: str = "clearing"
    sweep_from_view_ray: bool = True
    mirror_roles: bool = True
    avoid_pushed_leaf: bool = True
    tool_tilts_deg: tuple[float, ...] = TOOL_TILTS_DEG
    approach_orientations: tuple[str, ...] = ()
    intrinsics: Intrinsics = D435I_1280X720
    ik: IKConfig = field(default_factory=IKConfig)
    planning: PlanningConfig = field(default_factory=PlanningConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)
    tried_pushes: tuple[tuple[int, str], ...] = ()
    clearing_pusher: bool = True

    def __post_init__(self) -> None:
        if self.push_direction not in PUSH_DIRECTIONS:
            raise ValueError(f"push_direction must be one of {PUSH_DIRECTIONS}, "
                             f"got {self.push_direction!r}")
        for name in self.approach_orientations:
            orientation_named(np.eye(3), name)  # ValueError: no such orientation
