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


def reach_map(robot: RobotModel, side: str, R_ee_base: FloatArray,  # noqa: N803
              xs_m: tuple[float, ...], ys_m: tuple[float, ...], zs_m: tuple[float, ...]
              ) -> np.ndarray:
    """Where ``side``'s TCP reaches with the fixed orientation ``R_ee_base``: a boolean array
    indexed [z, x, y] over the grid ``zs_m`` x ``xs_m`` x ``ys_m`` [m, B] (IK of Eq. 29 with
    a self-collision-free solution, no scene obstacles; deterministic)."""
    checker = CollisionWorld(robot).checker()
    out = np.zeros((len(zs_m), len(xs_m), len(ys_m)), dtype=bool)
    for k, z in enumerate(zs_m):
        for i, x in enumerate(xs_m):
            for j, y in enumerate(ys_m):
                try:
                    solve_ik(robot, build_ik(side, Pose(R_ee_base, np.array([x, y, z])),
                                             robot.q_home, 0, _IK), accept=checker.is_free)
                except IKFailure:
                    continue
                out[k, i, j] = True
    return out


def reachable_grid(robot: RobotModel, side: str, R_ee_base: FloatArray) -> FloatArray:  # noqa: N803
    """The points of the fixed grid (:data:`GRID_X_M` x :data:`GRID_Y_M` x :data:`GRID_Z_M`)
    [m, B] where ``side``'s TCP reaches with ``R_ee_base`` (n x 3, ordered x, y, z)."""
    hit = reach_map(robot, side, R_ee_base, GRID_X_M, GRID_Y_M, GRID_Z_M)
    out = [(x, y, z) for i, x in enumerate(GRID_X_M) for j, y in enumerate(GRID_Y_M)
           for k, z in enumerate(GRID_Z_M) if hit[k, i, j]]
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
