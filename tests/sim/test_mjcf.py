"""MJCF building: the XML compiles, leaves are hinged and compliant, stems are static."""

from __future__ import annotations

import mujoco
import numpy as np

from agrilogic.sim.canopy import generate_canopy
from agrilogic.sim.mjcf import build_mjcf, compile_scene


def test_mjcf_compiles_and_indexes_every_plant_geom() -> None:
    canopy = generate_canopy(2, "ripe_leaf_occluded")
    scene = compile_scene(canopy, 320, 180)
    model = scene.model
    n_geoms = sum(len(p.geoms) for p in canopy.parts)
    assert int((scene.geom_part[:-1] > 0).sum()) == n_geoms
    assert scene.geom_part[-1] == 0  # background lookups (-1) map to "no part"
    leaves = [p for p in canopy.parts if p.kind == "leaf"]
    balls = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_BALL]
    assert len(balls) == len(leaves)
    assert np.all(model.jnt_stiffness[balls] > 0)
    assert model.nu == 6  # three slide servos per proxy tool (the default arms)


def test_build_is_inspectable_text() -> None:
    spec = build_mjcf(generate_canopy(2, "nothing_to_do"), 640, 360)
    assert spec.xml.startswith("<mujoco") and 'name="d435i"' in spec.xml
