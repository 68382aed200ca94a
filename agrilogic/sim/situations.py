"""The planted situations behind the scenario presets (Section 4.2's rule-sheet cases).

Each function adds (or recolours) organs so that one part becomes the intended
reference target: a ripe fruit in the open, behind a leaf or behind a stem; a dense
unripe cluster, optionally behind a leaf; a leaf hidden behind another leaf.

A draw whose row leaves no room for the planted truss raises :class:`UnplantableDraw`: the
densities are fine, the draw is not; the variant loops (``generate_scene``, a trial's
``observe``) then draw the next canopy variant.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from agrilogic.errors import AgrilogicError, InputError
from agrilogic.sim.plants import CAMERA_POS_B, CANOPY_Z0_M, FRUIT_RGBA, Geom, PlantBuilder


class UnplantableDraw(AgrilogicError):
    """A canopy draw (seed, variant) whose row leaves no room for the scenario's planted situation.

    Not bad input: the same seed's next variant is drawn instead. Attributes: ``problem`` (what
    could not be planted) and ``where`` (the draw: scenario, seed, variant; "" inside the builder).
    """

    def __init__(self, problem: str, where: str = "") -> None:
        self.problem = problem
        self.where = where
        super().__init__(f"{where}: {problem}" if where else problem)


# Heights (on the central plant) a planted truss is tried at before the draw is unplantable.
TRUSS_TRIES = 20


def _recolour(b: PlantBuilder, pid: int, colour: str) -> None:
    p = b._parts[pid - 1]
    g = p.geoms[0]
    b._parts[pid - 1] = replace(p, colour=colour, geoms=(replace(g, rgba=FRUIT_RGBA[colour]),))


def _demote_ripe(b: PlantBuilder) -> None:
    for p in b.parts():
        if p.kind == "fruit" and p.colour == "red":
            _recolour(b, p.part_id, "yellow" if b.rng.uniform() < 0.4 else "green")


def _fruits(b: PlantBuilder) -> list[int]:
    return [p.part_id for p in b.parts() if p.kind == "fruit"]


def _central_plant(b: PlantBuilder) -> int:
    return b.dens.plants // 2


def _new_truss(b: PlantBuilder, n: int, gap: tuple[float, float], colours: list[str]) -> list[int]:
    plant = _central_plant(b)
    for _ in range(TRUSS_TRIES):
        ids = b.add_truss(plant, float(b.rng.uniform(0.34, 0.46)) + CANOPY_Z0_M, n, gap,
                         colours)
        if ids:
            return ids
    # the row's own trusses fill the band in front of the central stem at every height tried
    raise UnplantableDraw(f"no room on the central plant for the scenario's truss "
                          f"({TRUSS_TRIES} heights tried)")


# How far in front of the covered organ's surface (towards the camera) a planted leaf
# blade hangs [m]: far enough that a pushing gripper fits between leaf and fruit, and
# nearer than the approach pose (Eq. (26): Δ_app = 0.10 m), so that the leaf stands between
# the approaching gripper and the organ and the approach alone has no access (the rule
# sheet's cooperation, asp/reference.lp). Farther blades (0.09-0.13 m before) let the
# approach alone reach the organ with a clear view in 25 of 26 draws.
LEAF_STANDOFF_M = (0.07, 0.09)
# How far the blade's centre sits to the side of the organ's line of sight, in organ radii
# (on the robot's left, below): under one radius, the blade covers the gripper's view.
LEAF_LATERAL_RADII = (0.2, 0.7)
LEAF_LEFT_SHARE = 1.0  # share of planted leaves offset to the robot's left of the organ


def _leaf_over(b: PlantBuilder, point: np.ndarray, radius: float, plant: int) -> int:
    """A leaf hanging from above whose blade passes between the camera and ``point``."""
    rng = b.rng
    ray = point - CAMERA_POS_B
    ray = ray / np.linalg.norm(ray)
    front = point - ray * (radius + rng.uniform(LEAF_STANDOFF_M[0], LEAF_STANDOFF_M[1]))
    # On the robot's left (+y) of the organ: the secondary (left) arm pushes it without
    # reaching across the primary (right) arm's approach corridor.
    side = 1.0 if rng.uniform() < LEAF_LEFT_SHARE else -1.0
    lateral = side * rng.uniform(*LEAF_LATERAL_RADII) * radius
    front = front + np.array([0.0, lateral, rng.uniform(-0.3, 0.3) * radius])
    anchor = b.stem_point(plant, float(point[2] + rng.uniform(0.12, 0.18)))
    direc = front - anchor
    length = float(np.linalg.norm(direc)) - rng.uniform(0.01, 0.03)
    return b.add_leaf(plant, anchor, direc, length, 3, (0.03, 0.042))


def plant_situation(b: PlantBuilder, kind: str) -> int | None:
    """Plant ``kind`` into the builder's row; returns the intended target part id."""
    rng = b.rng
    if kind == "none":
        _demote_ripe(b)
        return None
    if kind == "ripe_free":
        _demote_ripe(b)
        fruits = _fruits(b) or _new_truss(b, 2, (0.01, 0.05), ["green", "green"])
        picks = rng.choice(fruits, size=min(len(fruits), int(rng.integers(1, 3))), replace=False)
        for pid in sorted(int(p) for p in picks):
            _recolour(b, pid, "red")
        return int(min(picks))
    if kind in ("leaf_over_ripe", "leaf_over_cluster", "unripe_cluster", "leaf_over_leaf"):
        _demote_ripe(b)
    if kind == "leaf_over_ripe":
        target = _new_truss(b, 1, (0.01, 0.05), ["red"])[0]
        g = b.part(target).geoms[0]
        _leaf_over(b, np.asarray(g.pos), g.size[0], _central_plant(b))
        return target
    if kind == "stem_over_ripe":
        _demote_ripe(b)
        plant = _central_plant(b)
        stem_id = plant + 1
        z = float(rng.uniform(0.34, 0.46)) + CANOPY_Z0_M
        s = b.stem_point(plant, z)
        ray = (s - CAMERA_POS_B) / np.linalg.norm(s - CAMERA_POS_B)
        r = float(rng.uniform(0.022, 0.03))
        lateral = np.array([-ray[1], ray[0], 0.0]) * rng.uniform(-0.4, 0.4) * r
        centre = s + ray * (r + b._stems[plant][2] + rng.uniform(0.008, 0.02)) + lateral
        node = b.stem_point(plant, z + 0.06) + ray * 0.012
        return b.add_fruit(plant, stem_id, node, centre, r, "red")
    if kind in ("unripe_cluster", "leaf_over_cluster"):
        colours = ["green" if rng.uniform() < 0.7 else "yellow" for _ in range(6)]
        ids = _new_truss(b, int(rng.integers(4, 7)), (0.001, 0.008), colours)
        target = min(ids, key=lambda pid: (b.part(pid).geoms[0].size[0], pid))
        if kind == "leaf_over_cluster":
            g = b.part(target).geoms[0]
            _leaf_over(b, np.asarray(g.pos), g.size[0], _central_plant(b))
        return target
    if kind == "leaf_over_leaf":
        fruit = _new_truss(b, 1, (0.01, 0.05), ["green"])[0]
        g = b.part(fruit).geoms[0]
        under = _leaf_over(b, np.asarray(g.pos), g.size[0], _central_plant(b))
        rachis: Geom = b.part(under).geoms[0]  # its middle: above the fruit, clear of it
        _leaf_over(b, np.asarray(rachis.pos), 0.015, _central_plant(b))
        return under
    raise InputError("scenario", f"unknown planted situation {kind!r}")
