"""Labelled RGB-D frames of the simulated canopies, and the pixel model trained on them.

Every pixel of a rendered frame is labelled from the simulator's instance image with its organ:
background, leaf, stem, pedicel, or fruit by colour (red, yellow, green;
:data:`perception.pixels.net.CLASSES`). ``agrilogic sim pixel-model`` renders every preset of
the given seeds (only the project's own simulated canopies: no photograph enters the model) and
trains :mod:`perception.pixels.net` on them, for ``--pixel-objects``
(:mod:`perception.pixels.objects`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

from agrilogic.errors import InputError
from agrilogic.sim.bundle import SimScene, _gt_id_image, build_scene
from agrilogic.sim.canopy import SCENARIOS, UnplantableDraw
from perception.pixels.net import CLASSES, Frame

#: The seeds of the model the docs measure: none of them is a campaign's (those are 0-2, 1000+).
DEFAULT_SEEDS = (5000, 5017)


def labelled(scene: SimScene) -> Frame:
    """The rendered frame of ``scene`` with every pixel's organ class."""
    seg = _gt_id_image(scene.obs, scene.graph)
    lut = np.zeros(int(seg.max()) + 1, dtype=np.uint8)
    for o in scene.graph["objects"]:
        colour = next((a for a in o.get("attributes", []) if a in CLASSES[4:]), "green")
        lut[int(o["id"])] = CLASSES.index(colour) if o["class"] == "fruit" else CLASSES.index(str(o["class"]))
    return Frame(np.asarray(scene.obs.rgb), scene.obs.depth_m.astype(np.float32), lut[seg],
                 float(scene.obs.intrinsics.fx))


def frames(first: int, last: int, width: int = 640, height: int = 360,
           log: Callable[[str], None] | None = None) -> Iterator[Frame]:
    """The labelled frames of every preset of the seeds ``first`` .. ``last`` - 1, presets in name
    order (a preset a seed cannot plant is left out)."""
    for seed in range(first, last):
        for scenario in sorted(SCENARIOS):
            try:
                scene = build_scene(seed, scenario, width, height)
            except UnplantableDraw:
                continue
            try:
                yield labelled(scene)
            finally:
                scene.close()
        if log is not None:
            log(f"seed {seed}: rendered")


def parse_seeds(text: str) -> tuple[int, int]:
    """``FIRST:LAST`` (LAST excluded) -> (first, last).

    Raises:
        InputError: not two integers, or an empty or negative range.
    """
    try:
        first, last = (int(v) for v in text.split(":"))
    except ValueError:
        raise InputError("--seeds", f"must be FIRST:LAST, got {text!r}") from None
    if first < 0 or last <= first:
        raise InputError("--seeds", f"{text!r} is an empty range (LAST is excluded)")
    return first, last
