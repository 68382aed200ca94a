"""The centre of an arm's workspace for the camera-facing TCP orientation (cart placement).

An arm's *workspace centre* here is the centroid of the TCP positions on a fixed grid in
front of the robot (:data:`GRID_X_M` x :data:`GRID_Y_M` x :data:`GRID_Z_M`, base frame B)
where inverse kinematics (Eq. 29) finds a self-collision-free solution with the fixed
orientation R_EE^B (Section 3.4.2), no scene obstacles. It is where a target's approach
pose (Eq. 26) has the most room in every direction; the simulated greenhouse parks its
cart so that the reference target's approach pose lies near it
(agrilogic/sim/placement.py). Deterministic (IK restarts are seeded); about 5 s per arm,
so callers cache it per robot.
"""

from __future__ import annotations

import numpy as np

from motion.camera import FloatArray, frozen_array
from motion.collision import CollisionWorld
from motion.errors import IKFailure
from motion.ik import IKConfig, build_ik, solve_ik
from motion.primitives import Pose
from motion.robot import RobotModel

GRID_X_M = tuple(round(0.35 + 0.05 * k, 2) for k in range(10))  # 0.35 .. 0.80 m forward
GRID_Y_M = tuple(round(-0.6 + 0.1 * k, 1) for k in range(13))  # -0.6 .. 0.6 m, left +
GRID_Z_M = (1.05, 1.25)  # the canopy's working zone (trusses 1.0-1.35 m above the base)
_IK = IKConfig(restarts=4)


def reachable_grid(robot: RobotModel, side: str, R_ee_base: FloatArray) -> FloatArray:  # noqa: N803
    """The grid points [m, B] where ``side``'s TCP reaches with ``R_ee_base`` (n x 3)."""
    checker = CollisionWorld(robot).checker()
    out = []
    for x in GRID_X_M:
        for y in GRID_Y_M:
            for z in GRID_Z_M:
                p = np.array([x, y, z])
                try:
                    solve_ik(robot, build_ik(side, Pose(R_ee_base, p), robot.q_home, 0, _IK),
                             accept=checker.is_free)
                except IKFailure:
                    continue
                out.append(p)
    return frozen_array(np.asarray(out, dtype=np.float64).reshape(-1, 3))


def workspace_centre(robot: RobotModel, side: str, R_ee_base: FloatArray) -> FloatArray:  # noqa: N803
    """The centroid of :func:`reachable_grid` [m, B].

    Raises:
        ValueError: no grid point is reachable (not a usable arm for this orientation).
    """
    pts = reachable_grid(robot, side, R_ee_base)
    if not len(pts):
        raise ValueError(f"the {side} arm reaches no point of the workspace grid")
    return frozen_array(pts.mean(axis=0))
