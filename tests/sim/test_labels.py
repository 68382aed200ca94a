"""Reference labels by the rule sheet (Section 4.2) on known scenes."""

from __future__ import annotations

import pytest

from agrilogic.sim.bundle import generate_scene, scene_from_canopy
from agrilogic.sim.fixtures import hand_scene


@pytest.mark.parametrize(("plate", "colour", "expected"), [
    ("leaf", "red", ("harvest", True)),
    ("stem", "red", ("harvest", False)),
    ("none", "red", ("harvest", False)),
    ("leaf", "green", ("idle", False)),
])
def test_rule_sheet_on_hand_built_scenes(plate: str, colour: str,
                                         expected: tuple[str, bool]) -> None:
    sim = scene_from_canopy(hand_scene(plate, colour), 160, 90)
    try:
        lab = sim.labels
    finally:
        sim.close()
    assert (lab["task"], lab["cooperation"]) == expected
    if expected[0] == "harvest":
        target = next(o for o in sim.graph["objects"] if o["id"] == lab["target_id"])
        assert target["class"] == "fruit" and target["attributes"] == ["red"]


@pytest.mark.parametrize("scenario", ["dense_unripe_occluded", "heavy_foliage"])
def test_presets_reach_their_intended_labels(scenario: str) -> None:
    sim = generate_scene(4, scenario, 320, 180)
    try:
        assert sim.labels["matches_scenario"] is True
    finally:
        sim.close()
