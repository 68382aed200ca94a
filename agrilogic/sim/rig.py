"""Where the robot and its camera stand in the simulated greenhouse.

The simulation's frame B *is* the robot's ``base`` link frame of the motion layer
(x forward to the row, y left, z up), and the robot's base stands on the cart top at
B's origin with the torso upright. The D435i-like camera is torso-mounted at
(0.10, 0, 1.12) m looking straight along +x (``T_BASE_CAMERA``): a horizontal view keeps
vertical stems fronto-parallel, which is what the gate's box-based stem reconstruction
assumes (see docs/sim.md). ``head_camera_pose`` reproduces motion.robot's default head
camera (``link_head_2`` + the RB-Y1 ``head_mount``, head tilted by ``head_rad[1]``) from
the embedded model's offsets without Pinocchio; a test checks it against
``motion.robot.load_robot().T_base_head_camera``.
"""

from __future__ import annotations

import numpy as np

from motion.embedded import HEAD, HEAD_BASE_XYZ_M, TORSO
from motion.robot import R_HEAD_OPTICAL, RobotConfig


def _rot(axis: tuple[float, ...], angle: float) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    out: np.ndarray = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
    return out


def head_camera_pose(config: RobotConfig | None = None) -> np.ndarray:
    """T_base_camera (4x4, optical frame: x right, y down, z forward) of the head camera."""
    cfg = config or RobotConfig()
    t = np.eye(4)
    chain = [(j, cfg.torso_rad[i]) for i, j in enumerate(TORSO)]
    for joint, q in chain:
        step = np.eye(4)
        step[:3, :3], step[:3, 3] = _rot(joint.axis, q), joint.xyz_m
        t = t @ step
    mount = np.eye(4)
    mount[:3, 3] = HEAD_BASE_XYZ_M
    t = t @ mount
    for joint, q in zip(HEAD, cfg.head_rad, strict=True):
        step = np.eye(4)
        step[:3, :3], step[:3, 3] = _rot(joint.axis, q), joint.xyz_m
        t = t @ step
    optical = np.eye(4)
    optical[:3, :3], optical[:3, 3] = np.asarray(R_HEAD_OPTICAL), cfg.camera_mount_m
    return t @ optical


def chest_camera_pose(pos_b: tuple[float, float, float] = (0.10, 0.0, 1.12)) -> np.ndarray:
    """T_base_camera of a D435i on the torso front, looking straight along +x (no pitch)."""
    t = np.eye(4)
    t[:3, :3] = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
    t[:3, 3] = pos_b
    return t


HEAD_T_BASE_CAMERA = head_camera_pose()
T_BASE_CAMERA = chest_camera_pose()
CAMERA_POS_B = T_BASE_CAMERA[:3, 3].copy()
CAMERA_AXIS_B = T_BASE_CAMERA[:3, 2].copy()  # the optical axis z^B (Eq. 26)
CAMERA_UP_B = -T_BASE_CAMERA[:3, 1].copy()  # image "up"
for _a in (HEAD_T_BASE_CAMERA, T_BASE_CAMERA, CAMERA_POS_B, CAMERA_AXIS_B, CAMERA_UP_B):
    _a.setflags(write=False)
