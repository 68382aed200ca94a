"""Seeded procedural tomato canopies: a row section in front of the robot's cart.

Frames: everything is in the robot base frame ``B`` (metres): x forward towards the
row, y to the robot's left, z up; the cart top is z = 0 and the floor z = -0.8.
Stems, pedicels and fruits are rigid (static geometry); each leaf is one compliant
body hinged at its petiole with a ball joint, a spring and a damper (Eq. (17):
leaf -> flexible, everything else rigid). A scenario preset fixes the densities and
plants the situation the paper's rule sheet (Section 4.2) distinguishes.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from agrilogic.errors import InputError
from agrilogic.sim.plants import (
    Densities,
    Geom,
    Leaf,
    Part,
    PlantBuilder,
)
from agrilogic.sim.situations import UnplantableDraw, plant_situation

__all__ = [
    "Canopy",
    "Densities",
    "Geom",
    "Leaf",
    "Lighting",
    "Part",
    "SCENARIOS",
    "Scenario",
    "UnplantableDraw",
    "generate_canopy",
    "place_canopy",
    "scenario_mix",
]


@dataclass(frozen=True)
class Lighting:
    """One key light and the headlight; ranges are sampled per seed."""

    key_diffuse: float = 0.7
    key_azimuth_rad: float = 0.0
    key_elevation_rad: float = 0.9
    ambient: float = 0.25


@dataclass(frozen=True)
class LightingRange:
    """Configurable range the lighting is drawn from (uniform per seed)."""

    key_diffuse: tuple[float, float] = (0.45, 0.85)
    key_azimuth_rad: tuple[float, float] = (-0.8, 0.8)
    key_elevation_rad: tuple[float, float] = (0.6, 1.2)
    ambient: tuple[float, float] = (0.15, 0.35)

    def sample(self, rng: np.random.Generator) -> Lighting:
        def u(r: tuple[float, float]) -> float:
            return float(rng.uniform(r[0], r[1]))

        return Lighting(u(self.key_diffuse), u(self.key_azimuth_rad),
                        u(self.key_elevation_rad), u(self.ambient))


@dataclass(frozen=True)
class Scenario:
    """A preset: densities plus the planted situation and the labels it is meant to get.

    ``plant`` names the planted situation: ``none``, ``ripe_free``, ``leaf_over_ripe``,
    ``stem_over_ripe``, ``unripe_cluster``, ``leaf_over_cluster``, ``leaf_over_leaf``.
    ``intended`` is the (task, cooperation) pair the rule sheet should assign.
    """

    name: str
    densities: Densities
    plant: str
    intended: tuple[str, bool]


def _d(**kw: object) -> Densities:
    return Densities(**kw)  # type: ignore[arg-type]


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("ripe_free", _d(ripe_fraction=0.0, leaves_per_plant=(1, 2)),
                 "ripe_free", ("harvest", False)),
        Scenario("ripe_leaf_occluded", _d(ripe_fraction=0.0, leaves_per_plant=(1, 2)),
                 "leaf_over_ripe", ("harvest", True)),
        Scenario("ripe_stem_occluded", _d(ripe_fraction=0.0, leaves_per_plant=(1, 2)),
                 "stem_over_ripe", ("harvest", False)),
        Scenario("dense_unripe", _d(ripe_fraction=0.0, leaves_per_plant=(0, 1),
                                    fruits_per_truss=(2, 3)),
                 "unripe_cluster", ("thin", False)),
        Scenario("dense_unripe_occluded", _d(ripe_fraction=0.0, leaves_per_plant=(0, 1),
                                             fruits_per_truss=(2, 3)),
                 "leaf_over_cluster", ("thin", True)),
        Scenario("heavy_foliage", _d(ripe_fraction=0.0, leaves_per_plant=(3, 4),
                                     fruits_per_truss=(1, 2)),
                 "none", ("prune", False)),
        Scenario("heavy_foliage_occluded", _d(ripe_fraction=0.0, leaves_per_plant=(3, 4),
                                              fruits_per_truss=(1, 2)),
                 "leaf_over_leaf", ("prune", True)),
        Scenario("nothing_to_do", _d(ripe_fraction=0.0, leaves_per_plant=(0, 1),
                                     fruits_per_truss=(1, 1), trusses_per_plant=(0, 1)),
                 "none", ("idle", False)),
    )
}

# The paper's ground-truth distribution (Section 4.3): 11 harvesting, 14 pruning and
# 25 thinning trials of 50, 14 of them cooperative (5 + 4 + 5).
PAPER_MIX: dict[str, int] = {
    "ripe_free": 4, "ripe_leaf_occluded": 5, "ripe_stem_occluded": 2,
    "heavy_foliage": 10, "heavy_foliage_occluded": 4,
    "dense_unripe": 20, "dense_unripe_occluded": 5,
}


@dataclass(frozen=True)
class Canopy:
    """A generated row section: parts in id order, plus what generated it."""

    seed: int
    scenario: str
    parts: tuple[Part, ...]
    lighting: Lighting
    planted_target: int | None = None
    variant: int = 0
    # Where the cart is parked relative to the generated row (agrilogic/sim/placement.py):
    # the row's shift in B [m] (dx < 0: the row comes closer; dy along the row); the
    # parts above already carry it. (0, 0) = the default stop.
    placement_m: tuple[float, float] = (0.0, 0.0)

    def part(self, part_id: int) -> Part:
        """The part with this id; raises InputError if there is none."""
        for p in self.parts:
            if p.part_id == part_id:
                return p
        raise InputError("canopy", f"no part with id {part_id}")

    def children(self, part_id: int) -> tuple[Part, ...]:
        return tuple(p for p in self.parts if p.parent_id == part_id)


def _shift(p: tuple[float, float, float], dx: float, dy: float) -> tuple[float, float, float]:
    return (float(p[0]) + dx, float(p[1]) + dy, float(p[2]))


def place_canopy(canopy: Canopy, dx_m: float, dy_m: float) -> Canopy:
    """``canopy`` as seen from a cart parked ``(dx_m, dy_m)`` further along: every organ, the
    leaves' hinges and (through ``placement_m``) the greenhouse film shift in B, heights never
    change (agrilogic/sim/placement.py chooses the stops); composes with an earlier placement."""
    parts = []
    for p in canopy.parts:
        geoms = tuple(replace(g, pos=_shift(g.pos, dx_m, dy_m)) for g in p.geoms)
        leaf: Leaf | None = None if p.leaf is None else replace(
            p.leaf, anchor=_shift(p.leaf.anchor, dx_m, dy_m))
        parts.append(Part(p.part_id, p.kind, p.parent_id, p.plant, geoms, p.colour, leaf))
    ox, oy = canopy.placement_m
    return replace(canopy, parts=tuple(parts),
                   placement_m=(round(ox + dx_m, 6), round(oy + dy_m, 6)))


def get_scenario(name: str) -> Scenario:
    """The preset called ``name``; unknown names raise InputError listing the presets."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise InputError(
            "--scenario", f"unknown scenario {name!r} (expected one of: {', '.join(SCENARIOS)})"
        ) from None


def generate_canopy(
    seed: int,
    scenario: str = "ripe_leaf_occluded",
    densities: Densities | None = None,
    lighting: LightingRange | None = None,
    variant: int = 0,
) -> Canopy:
    """Generate the canopy for ``seed`` under a preset (densities may be overridden).

    Deterministic: the same arguments give the same parts, bit for bit. ``variant``
    draws another canopy for the same seed (bundles use it to hit the intended labels).
    Raises InputError for an unknown scenario or impossible densities, and
    :class:`UnplantableDraw` (naming the draw) when this variant's row leaves no room for the
    scenario's planted situation (a few in a thousand draws): callers draw the next variant.
    """
    preset = get_scenario(scenario)
    dens = densities if densities is not None else preset.densities
    dens.check()
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), int(variant), 0xA6]))
    light = (lighting or LightingRange()).sample(rng)
    builder = PlantBuilder(rng, dens)
    builder.build_row()
    try:
        target = plant_situation(builder, preset.plant)
    except UnplantableDraw as exc:
        raise UnplantableDraw(exc.problem, f"{scenario} seed {seed} variant {variant}") from None
    return Canopy(seed=int(seed), scenario=scenario, parts=builder.parts(), lighting=light,
                  planted_target=target, variant=int(variant))


def scenario_mix(mix: str | dict[str, int] = "paper", seed: int = 0) -> tuple[str, ...]:
    """Scenario names for a campaign, shuffled deterministically by ``seed``.

    ``mix`` is ``"paper"`` (11 harvest / 14 prune / 25 thin of 50, 14 cooperative),
    a dict name -> count, or a string ``"name:count,name:count"``.
    """
    if isinstance(mix, str):
        if mix == "paper":
            counts = dict(PAPER_MIX)
        else:
            counts = {}
            for item in filter(None, (s.strip() for s in mix.split(","))):
                name, _, num = item.partition(":")
                if not num.strip().isdigit():
                    raise InputError("--mix", f"expected name:count, got {item!r}")
                counts[name.strip()] = int(num)
    else:
        counts = dict(mix)
    names: list[str] = []
    for name, count in counts.items():
        get_scenario(name)
        if count < 0:
            raise InputError("--mix", f"negative count for {name!r}")
        names.extend([name] * count)
    order = np.random.default_rng(seed).permutation(len(names))
    return tuple(names[i] for i in order)
