"""agrilogic/sim/pixel_frames.py: labelled frames of the simulated canopies, and ``--seeds``."""

from __future__ import annotations

import numpy as np
import pytest

from agrilogic.errors import InputError
from agrilogic.sim.pixel_frames import parse_seeds


def test_seeds_are_a_non_empty_range() -> None:
    assert parse_seeds("5000:5017") == (5000, 5017)
    for bad in ("5000", "a:b", "5:5", "9:2", "-1:3"):
        with pytest.raises(InputError, match="--seeds"):
            parse_seeds(bad)


def test_every_pixel_is_labelled_with_the_organ_the_simulator_drew() -> None:
    pytest.importorskip("mujoco")
    from agrilogic.sim.bundle import _gt_id_image, build_scene
    from agrilogic.sim.pixel_frames import labelled
    from perception.pixels.net import CLASSES

    scene = build_scene(3, "ripe_leaf_occluded", 160, 90)
    try:
        frame = labelled(scene)
        ids = _gt_id_image(scene.obs, scene.graph)
        objects = {int(o["id"]): o for o in scene.graph["objects"]}
    finally:
        scene.close()
    assert frame.rgb.shape == (90, 160, 3) and frame.classes.shape == (90, 160) and frame.fx_px > 0
    assert (frame.classes[ids == 0] == 0).all()  # no object: background
    for oid, o in objects.items():
        got = set(np.unique(frame.classes[ids == oid]).tolist())
        want = next(a for a in o["attributes"] if a in CLASSES[4:]) if o["class"] == "fruit" else o["class"]
        assert got == {CLASSES.index(want)}, (oid, o["class"], got)
    assert {CLASSES.index("leaf"), CLASSES.index("red")} <= set(np.unique(frame.classes).tolist())
