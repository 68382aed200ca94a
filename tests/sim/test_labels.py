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


class _Verdict:
    def __init__(self, ok: bool) -> None:
        self.feasible = ok
        self.violations = () if ok else (_Unreachable(),)


class _Unreachable:
    code, is_error = "ik_unreachable", True


class _GateRejecting:
    """A stand-in for the motion gate that finds the given targets out of reach."""

    def __init__(self, unreachable: set[int]) -> None:
        self.unreachable, self.plans = unreachable, []

    def screen(self, plan: dict, scene: dict) -> _Verdict:
        self.plans.append(plan)
        return _Verdict(plan["target_id"] not in self.unreachable)


def test_feasibility_aware_label_takes_the_next_candidate_when_the_first_is_out_of_reach() -> None:
    from agrilogic.sim.labels import reference_labels

    sim = generate_scene(4, "dense_unripe_occluded", 320, 180)
    try:
        plain = reference_labels(sim.graph, sim.canopy)
        first, second = plain["candidates"][:2]
        gate = _GateRejecting({first})
        lab = reference_labels(sim.graph, sim.canopy, gate=gate)
    finally:
        sim.close()
    assert plain["target_id"] == first and plain["reference_feasible"] is None
    assert lab["target_id"] == second and lab["reference_feasible"] is True
    assert lab["candidates_tried"] == 2 and lab["infeasible_candidates"] == [["ik_unreachable"]]
    assert gate.plans[0]["actions"][-1] == {"primitive": "approach", "arm": "primary",
                                            "object_id": first}
    none = reference_labels(sim.graph, sim.canopy, gate=_GateRejecting(set(plain["candidates"])))
    assert none["reference_feasible"] is False and none["target_id"] == first


def test_rule_sheet_is_the_lp_file_and_shares_cluster_min_with_algorithm_1() -> None:
    from agrilogic.ruleset import packaged_dir

    sheet = (packaged_dir() / "reference.lp").read_text()
    agronomy = (packaged_dir() / "agronomy.lp").read_text()
    assert "#const sheet_leaf_min = 5." in agronomy and "#const delta_leaf = 3." in agronomy
    assert "#const" not in sheet.split("Display")[0].split("Define")[1]  # no copies
    assert "#const cluster_min" not in sheet and "#const cluster_min = 3." in agronomy
    sim = generate_scene(4, "heavy_foliage", 320, 180)
    try:
        assert sim.labels["rule_sheet"]["cluster_min"] == 3
        assert sim.labels["rule_sheet"]["sheet_leaf_min"] == 5
    finally:
        sim.close()
