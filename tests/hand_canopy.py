"""Hand-built tiny canopies with known geometry, for the simulator's tests.

Test-only: tests/conftest.py makes it importable as ``hand_canopy`` (``from hand_canopy import
hand_scene``), as ``--import-mode=importlib`` cannot import a sibling file by name.
"""

from __future__ import annotations

import numpy as np

from agrilogic.sim.canopy import Canopy, Lighting
from agrilogic.sim.plants import (
    FLOOR_Z_M,
    TOP_Z_M,
    Geom,
    Leaf,
    Part,
    Rgba,
    capsule,
    quat_from_axes,
)
from agrilogic.sim.rig import CAMERA_AXIS_B, CAMERA_POS_B, CAMERA_UP_B

# The fruit sits on the optical axis 0.60 m from the camera (its front surface at 0.57 m),
# inside both arms' workspace.
HAND_FRUIT_B = CAMERA_POS_B + 0.60 * CAMERA_AXIS_B
HAND_FRUIT_RADIUS_M = 0.03
_LEFT_B = np.array([0.0, 1.0, 0.0])
_HORIZONTAL_AXIS_B = np.array([CAMERA_AXIS_B[0], CAMERA_AXIS_B[1], 0.0]) / np.linalg.norm(
    CAMERA_AXIS_B[:2])


def _vertical(point: np.ndarray, radius: float, rgba: Rgba) -> Geom:
    return capsule(np.array([point[0], point[1], FLOOR_Z_M]),
                   np.array([point[0], point[1], TOP_Z_M]), radius, rgba)


def hand_scene(plate: str = "leaf", fruit_colour: str = "red") -> Canopy:
    """A stem, a pedicel, one fruit 0.6 m down the optical axis, and a plate in front.

    ``plate="leaf"``: a hinged leaf plate 0.1 m in front of the fruit (towards the camera),
    shifted 3.5 cm left and 2.5 cm up in the image, facing the camera; ``plate="stem"``:
    a second stem 5 cm in front of the fruit; ``"none"``.
    """
    fruit_c = HAND_FRUIT_B
    stem_at = fruit_c + 0.06 * _HORIZONTAL_AXIS_B + 0.12 * _LEFT_B
    node = stem_at - 0.01 * _HORIZONTAL_AXIS_B - 0.01 * _LEFT_B + np.array([0, 0, 0.07])
    green = (0.3, 0.5, 0.2, 1)
    parts = [
        Part(1, "stem", None, 0, (_vertical(stem_at, 0.008, green),)),
        Part(2, "pedicel", 1, 0, (capsule(node, fruit_c + [0, 0, 0.027], 0.0025, green),)),
        Part(3, "fruit", 2, 0, (Geom("sphere", tuple(fruit_c), (HAND_FRUIT_RADIUS_M, 0, 0),
                                     rgba=(0.8, 0.1, 0.1, 1)),), fruit_colour),
    ]
    if plate == "leaf":
        centre = fruit_c - 0.10 * CAMERA_AXIS_B + 0.035 * _LEFT_B + 0.025 * CAMERA_UP_B
        # the plate's local z (its normal) points at the camera, its x along image "left"
        normal = -CAMERA_AXIS_B
        quat = quat_from_axes(_LEFT_B, np.cross(normal, _LEFT_B), normal)
        parts.append(Part(4, "leaf", 1, 0, (Geom("ellipsoid", tuple(centre), (0.045, 0.04, 0.002),
                                                 quat, (0.2, 0.45, 0.15, 1)),),
                          leaf=Leaf(tuple(centre + np.array([0, 0, 0.095])), 0.04, 0.002)))
    elif plate == "stem":
        parts.append(Part(4, "stem", None, 1, (
            _vertical(fruit_c - 0.05 * _HORIZONTAL_AXIS_B, 0.012, green),)))
    return Canopy(seed=0, scenario="hand", parts=tuple(parts), lighting=Lighting())
