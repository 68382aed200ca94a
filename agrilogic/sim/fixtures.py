"""Hand-built tiny canopies with known geometry (tests, docs, debugging)."""

from __future__ import annotations

import numpy as np

from agrilogic.sim.canopy import Canopy, Lighting
from agrilogic.sim.plants import Geom, Leaf, Part, capsule

# R_y(90 deg): the plate's local z (its normal) points along base x, at the camera.
FACING_CAMERA = (float(np.cos(np.pi / 4)), 0.0, float(np.sin(np.pi / 4)), 0.0)


def hand_scene(plate: str = "leaf", fruit_colour: str = "red") -> Canopy:
    """A stem, a pedicel, one fruit at 0.6 m, and a plate between it and the camera.

    ``plate="leaf"``: a hinged leaf plate 0.1 m in front of the fruit, shifted 3.5 cm left
    and 2.5 cm up; ``plate="stem"``: a second stem just in front of the fruit; ``"none"``.
    """
    fruit_c = np.array([0.60, 0.0, 0.40])
    parts = [
        Part(1, "stem", None, 0, (capsule(np.array([0.66, 0.12, -0.8]),
                                          np.array([0.66, 0.12, 1.3]), 0.008,
                                          (0.3, 0.5, 0.2, 1)),)),
        Part(2, "pedicel", 1, 0, (capsule(np.array([0.65, 0.11, 0.47]), fruit_c + [0, 0, 0.027],
                                          0.0025, (0.3, 0.5, 0.2, 1)),)),
        Part(3, "fruit", 2, 0, (Geom("sphere", tuple(fruit_c), (0.03, 0, 0),
                                     rgba=(0.8, 0.1, 0.1, 1)),), fruit_colour),
    ]
    if plate == "leaf":
        centre = (0.50, 0.035, 0.425)
        parts.append(Part(4, "leaf", 1, 0, (Geom("ellipsoid", centre, (0.045, 0.04, 0.002),
                                                 FACING_CAMERA, (0.2, 0.45, 0.15, 1)),),
                          leaf=Leaf((0.50, 0.035, 0.52), 0.04, 0.002)))
    elif plate == "stem":
        parts.append(Part(4, "stem", None, 1, (capsule(np.array([0.55, 0.0, -0.8]),
                                                       np.array([0.55, 0.0, 1.3]), 0.012,
                                                       (0.3, 0.5, 0.2, 1)),)))
    return Canopy(seed=0, scenario="hand", parts=tuple(parts), lighting=Lighting())
