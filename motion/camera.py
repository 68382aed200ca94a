"""Pinhole RGB-D camera: intrinsics K, extrinsics ^B T_C, back-projection (Eqs. 24-25).

Frames: the camera frame C is the optical frame (z forward along the optical axis,
x right, y down in the image); the base frame B is the robot's ``base`` link. Units
are metres and pixels throughout.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from motion.errors import CameraError

FloatArray = NDArray[np.float64]


def frozen_array(values: ArrayLike, shape: tuple[int, ...] | None = None) -> FloatArray:
    """A float64 copy of ``values`` that cannot be written to (optionally shape-checked)."""
    out = np.array(values, dtype=np.float64)
    if shape is not None and out.shape != shape:
        raise ValueError(f"expected shape {shape}, got {out.shape}")
    out.setflags(write=False)
    return out


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics for a ``width`` x ``height`` image; focal lengths and centre in pixels."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise CameraError(f"image size must be positive, got {self.width}x{self.height}")
        for name in ("fx", "fy"):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0:
                raise CameraError(f"{name} must be a positive focal length in pixels, got {value}")
        for name in ("cx", "cy"):
            if not math.isfinite(getattr(self, name)):
                raise CameraError(f"{name} must be finite, got {getattr(self, name)}")

    @property
    def K(self) -> FloatArray:  # noqa: N802 - the paper's symbol
        """The 3x3 intrinsic matrix K of Eq. (24)."""
        return frozen_array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def contains(self, u_px: float, v_px: float) -> bool:
        """Whether the pixel (u, v) lies inside the image."""
        return 0.0 <= u_px <= self.width and 0.0 <= v_px <= self.height


# An Intel RealSense D435i colour stream at 1280x720 (typical factory calibration).
D435I_1280X720 = Intrinsics(width=1280, height=720, fx=915.0, fy=915.0, cx=640.0, cy=360.0)


def back_project(u_px: float, v_px: float, depth_m: float, intrinsics: Intrinsics) -> FloatArray:
    """Eq. (24): p^C = d K^-1 u for the pixel u = [u, v, 1]^T at depth d [m] (camera frame)."""
    x = (u_px - intrinsics.cx) / intrinsics.fx
    y = (v_px - intrinsics.cy) / intrinsics.fy
    return frozen_array([x * depth_m, y * depth_m, depth_m])


@dataclass(frozen=True)
class Camera:
    """A calibrated camera: intrinsics plus the camera-to-base transform ^B T_C [m].

    Attributes:
        intrinsics: K and the image size.
        T_base_camera: 4x4 homogeneous transform from the optical frame C to the base B.
        source: ``scene`` (given by the scene) or ``head_link`` (the robot model's head).
    """

    intrinsics: Intrinsics
    T_base_camera: FloatArray
    source: str = "scene"

    def __post_init__(self) -> None:
        object.__setattr__(self, "T_base_camera", _checked_transform(self.T_base_camera))

    @property
    def R_base_camera(self) -> FloatArray:  # noqa: N802 - ^B R_C
        """Rotational part ^B R_C of ^B T_C."""
        return frozen_array(self.T_base_camera[:3, :3])

    @property
    def z_base(self) -> FloatArray:
        """The optical axis z^B = ^B R_C [0, 0, 1]^T in the base frame (Eq. 26), unit length."""
        return frozen_array(self.T_base_camera[:3, 2])

    @property
    def p_camera_base(self) -> FloatArray:
        """The optical centre in the base frame [m]."""
        return frozen_array(self.T_base_camera[:3, 3])

    def to_base(self, p_camera: FloatArray) -> FloatArray:
        """Eq. (25): p̄^B = ^B T_C p̄^C, for a point in the camera frame [m]."""
        return frozen_array(self.T_base_camera[:3, :3] @ p_camera + self.T_base_camera[:3, 3])

    def pixel_to_base(self, u_px: float, v_px: float, depth_m: float) -> FloatArray:
        """Eqs. (24)-(25) chained: the base-frame point seen at pixel (u, v) and depth d [m]."""
        return self.to_base(back_project(u_px, v_px, depth_m, self.intrinsics))


def _checked_transform(value: object) -> FloatArray:
    try:
        T = np.array(value, dtype=np.float64)  # noqa: N806
    except (TypeError, ValueError) as exc:
        raise CameraError(f"T_base_camera is not a numeric 4x4 matrix ({exc})") from None
    if T.shape != (4, 4):
        raise CameraError(f"T_base_camera must be 4x4 row-major, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise CameraError("T_base_camera contains NaN or infinite entries")
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=1e-9):
        raise CameraError(f"T_base_camera's last row must be [0, 0, 0, 1], got {T[3].tolist()}")
    R = T[:3, :3]  # noqa: N806
    if not np.allclose(R.T @ R, np.eye(3), atol=1e-3) or np.linalg.det(R) < 0.0:
        raise CameraError("T_base_camera's rotation is not a proper rotation "
                          "(R^T R != I or det < 0)")
    T.setflags(write=False)
    return T


def _number(block: Mapping[str, object], key: str, default: float) -> float:
    value = block.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise CameraError(f"camera.{key} must be a number, got {value!r}")
    return float(value)


def camera_from_scene(
    scene: Mapping[str, object],
    T_base_camera_default: FloatArray,  # noqa: N803
    default_intrinsics: Intrinsics = D435I_1280X720,
) -> Camera:
    """The scene's camera, or the default one when the scene has no ``camera`` block.

    Missing intrinsics fall back to ``default_intrinsics`` key by key; a missing
    ``T_base_camera`` falls back to ``T_base_camera_default`` (the model's head link).

    Raises:
        CameraError: the block is not a mapping, or a value has the wrong type or shape.
    """
    block = scene.get("camera")
    if block is None:
        return Camera(default_intrinsics, T_base_camera_default, source="head_link")
    if not isinstance(block, Mapping):
        raise CameraError(f"must be an object, got {type(block).__name__}")
    d = default_intrinsics
    for key in ("width", "height"):
        value = block.get(key, getattr(d, key))
        if isinstance(value, bool) or not isinstance(value, int):
            raise CameraError(f"camera.{key} must be an integer pixel count, got {value!r}")
    intrinsics = Intrinsics(
        width=int(block.get("width", d.width)),
        height=int(block.get("height", d.height)),
        fx=_number(block, "fx", d.fx),
        fy=_number(block, "fy", d.fy),
        cx=_number(block, "cx", d.cx),
        cy=_number(block, "cy", d.cy),
    )
    if "T_base_camera" in block:
        return Camera(intrinsics, block["T_base_camera"], source="scene")
    return Camera(intrinsics, T_base_camera_default, source="head_link")
