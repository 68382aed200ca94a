"""Canopy generation: determinism, presets, bad input, the paper's scenario mix, the cart shift."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from agrilogic.errors import InputError
from agrilogic.sim.canopy import SCENARIOS, Densities, generate_canopy, place_canopy, scenario_mix


def test_same_seed_same_canopy_and_different_seed_differs() -> None:
    a, b = generate_canopy(7, "dense_unripe"), generate_canopy(7, "dense_unripe")
    assert a == b
    assert generate_canopy(8, "dense_unripe").parts != a.parts


def test_organs_form_a_tree_with_rigid_and_flexible_parts() -> None:
    c = generate_canopy(3, "heavy_foliage")
    kinds = Counter(p.kind for p in c.parts)
    assert kinds["stem"] == 3 and kinds["leaf"] >= 9
    ids = {p.part_id: p for p in c.parts}
    for p in c.parts:
        if p.kind == "fruit":
            assert ids[p.parent_id].kind == "pedicel" and p.colour in ("red", "green", "yellow")
        if p.kind == "pedicel":
            assert ids[p.parent_id].kind == "stem"
        assert (p.leaf is not None) == (p.kind == "leaf")


def test_unknown_scenario_and_impossible_densities_raise_input_error() -> None:
    with pytest.raises(InputError, match="unknown scenario 'jungle'"):
        generate_canopy(0, "jungle")
    with pytest.raises(InputError, match="plants must be"):
        generate_canopy(0, "ripe_free", densities=Densities(plants=0))
    with pytest.raises(InputError, match="fruits_per_truss"):
        generate_canopy(0, "ripe_free", densities=Densities(fruits_per_truss=(4, 2)))
    with pytest.raises(InputError, match="ripe_fraction"):
        Densities(ripe_fraction=1.5).check()


def test_paper_mix_matches_the_ground_truth_distribution() -> None:
    names = scenario_mix("paper", seed=1)
    assert len(names) == 50
    tasks = Counter(SCENARIOS[n].intended[0] for n in names)
    assert tasks == {"harvest": 11, "prune": 14, "thin": 25}
    assert sum(SCENARIOS[n].intended[1] for n in names) == 14
    assert scenario_mix("paper", seed=1) == names != scenario_mix("paper", seed=2)


def test_custom_mix_strings_and_bad_mixes() -> None:
    assert Counter(scenario_mix("ripe_free:2,nothing_to_do:1")) == {"ripe_free": 2,
                                                                   "nothing_to_do": 1}
    with pytest.raises(InputError):
        scenario_mix("ripe_free:two")
    with pytest.raises(InputError):
        scenario_mix("orchard:3")


def test_place_canopy_shifts_every_organ_and_the_leaf_hinges_and_composes() -> None:
    c = generate_canopy(3, "ripe_leaf_occluded")
    p = place_canopy(place_canopy(c, 0.02, -0.1), 0.01, 0.05)
    assert p.placement_m == pytest.approx((0.03, -0.05))
    for a, b in zip(c.parts, p.parts, strict=True):
        for ga, gb in zip(a.geoms, b.geoms, strict=True):
            assert np.subtract(gb.pos, ga.pos) == pytest.approx((0.03, -0.05, 0.0))
            assert gb.size == ga.size and gb.quat == ga.quat
        if a.leaf is not None:
            assert np.subtract(b.leaf.anchor, a.leaf.anchor) == pytest.approx((0.03, -0.05, 0))
    assert generate_canopy(3, "ripe_leaf_occluded") == c  # the default stop is unchanged
