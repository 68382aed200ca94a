"""Approach and push primitives: geometric goals from 3-D object centres (Eqs. 26-28).

Every goal is a :class:`Pose` of the tool-centre point (TCP) in the base frame. The TCP's
+z axis is the tool's pointing direction; the fixed camera-facing orientation R_EE^B
points it along the optical axis z^B, so the arm approaches along the depth ray.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from motion.camera import FloatArray, frozen_array

DELTA_APP_M = 0.10  # Eq. (26) default approach offset Δ_app [m]
ALPHA_M = 0.08  # Eq. (28) default push displacement α [m] (the plan's `displacement`)
PRECONTACT_M = 0.03  # pre-contact stand-off behind the occluder centre, along -v_dir [m]


@dataclass(frozen=True)
class Pose:
    """A rigid pose X^B = (R^B, p^B) of the TCP in the base frame (R: 3x3, p: [m])."""

    R: FloatArray
    p: FloatArray

    def __post_init__(self) -> None:
        R, p = frozen_array(self.R, (3, 3)), frozen_array(self.p, (3,))  # noqa: N806
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-6):
            raise ValueError("Pose.R is not a rotation matrix")
        object.__setattr__(self, "R", R)
        object.__setattr__(self, "p", p)

    @property
    def matrix(self) -> FloatArray:
        """The 4x4 homogeneous matrix of the pose."""
        T = np.eye(4)  # noqa: N806
        T[:3, :3], T[:3, 3] = self.R, self.p
        return frozen_array(T)

    def to_json(self) -> dict[str, list[float] | list[list[float]]]:
        return {"p_base_m": [round(float(x), 6) for x in self.p],
                "R_base": [[round(float(x), 6) for x in row] for row in self.R]}


@dataclass(frozen=True)
class Goal:
    """A named goal pose: ``label`` is ``approach``, ``push_precontact`` or ``push_end``."""

    label: str
    pose: Pose


def camera_facing_rotation(
    z_base: FloatArray, up_base: tuple[float, float, float] = (0.0, 0.0, 1.0), roll_rad: float = 0.0
) -> FloatArray:
    """The fixed reference orientation R_EE^B of Section 3.4.2.

    The TCP z axis is the optical axis z^B; its x axis is the base "up" direction projected
    orthogonally to z (the wrist's natural roll for a forward reach), then rolled by
    ``roll_rad`` about z. Falls back to the base x axis when z^B is vertical.
    """
    z = np.asarray(z_base, dtype=np.float64)
    z = z / np.linalg.norm(z)
    ref = np.asarray(up_base, dtype=np.float64)
    x = ref - (ref @ z) * z
    if np.linalg.norm(x) < 1e-6:
        x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    c, s = np.cos(roll_rad), np.sin(roll_rad)
    x, y = c * x + s * y, -s * x + c * y
    return frozen_array(np.column_stack([x, y, z]))


def approach_goal(p_tar_base: FloatArray, R_ee_base: FloatArray, delta_app_m: float) -> Goal:  # noqa: N803
    """Eq. (26): X_app^B = (R_EE^B, p_tar^B - Δ_app z^B), with z^B the TCP's z axis."""
    if delta_app_m <= 0.0:
        raise ValueError(f"Δ_app must be positive, got {delta_app_m} m")
    z_base = np.asarray(R_ee_base)[:, 2]
    return Goal("approach", Pose(R_ee_base, np.asarray(p_tar_base) - delta_app_m * z_base))


def push_direction(p_occ_base: FloatArray, p_tar_base: FloatArray) -> FloatArray:
    """Eq. (27): v_dir = (p_occ - p_tar) / ||p_occ - p_tar||.

    Raises:
        ValueError: the occluder and target centres coincide (direction undefined).
    """
    d = np.asarray(p_occ_base, dtype=np.float64) - np.asarray(p_tar_base, dtype=np.float64)
    n = float(np.linalg.norm(d))
    if n < 1e-6:
        raise ValueError("the occluder and target centres coincide: no push direction")
    return frozen_array(d / n)


def displaced_point(p_occ_base: FloatArray, v_dir: FloatArray, alpha_m: float) -> FloatArray:
    """Eq. (28): p_occ^B' = p_occ^B + α v_dir, α > 0 [m]."""
    if alpha_m <= 0.0:
        raise ValueError(f"the push displacement α must be positive, got {alpha_m} m")
    return frozen_array(np.asarray(p_occ_base) + alpha_m * np.asarray(v_dir))


def push_goals(
    p_occ_base: FloatArray,
    p_tar_base: FloatArray,
    R_ee_base: FloatArray,  # noqa: N803
    alpha_m: float,
    precontact_m: float = PRECONTACT_M,
) -> tuple[Goal, Goal, FloatArray]:
    """The push primitive: pre-contact pose, end pose (Eq. 28) and v_dir (Eq. 27).

    The pre-contact point is p_occ - δ_pre v_dir (on the target side of the occluder);
    the push is the straight TCP segment from there to p_occ'.
    """
    v = push_direction(p_occ_base, p_tar_base)
    p_pre = np.asarray(p_occ_base) - precontact_m * v
    return (Goal("push_precontact", Pose(R_ee_base, p_pre)),
            Goal("push_end", Pose(R_ee_base, displaced_point(p_occ_base, v, alpha_m))), v)


def straight_segment(start: Pose, end: Pose, step_m: float) -> tuple[Pose, ...]:
    """Poses every ≤ ``step_m`` [m] on the straight line start → end (orientation of start)."""
    length = float(np.linalg.norm(end.p - start.p))
    n = max(1, int(np.ceil(length / step_m)))
    return tuple(Pose(start.R, start.p + (end.p - start.p) * (i / n)) for i in range(n + 1))
