"""Reference labels by the rule sheet (Section 4.2) on known scenes."""

from __future__ import annotations

import pytest
from hand_canopy import hand_scene  # registered by tests/conftest.py

from agrilogic.plan import Action, Plan
from agrilogic.scene import Scene
from agrilogic.sim.bundle import generate_scene, scene_from_canopy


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
        self.actions = ()  # no screened push: reference_push_tier None


class _Unreachable:
    code, is_error = "ik_unreachable", True


class _GateRejecting:
    """A stand-in for the motion gate that finds the given targets out of reach."""

    def __init__(self, unreachable: set[int]) -> None:
        self.unreachable, self.plans = unreachable, []

    def screen_plan(self, plan: Plan, scene: Scene) -> _Verdict:
        self.plans.append(plan)
        return _Verdict(plan.target_id not in self.unreachable)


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
    assert gate.plans[0].actions[-1] == Action("approach", "primary", first)
    assert plain["reference_push_tier"] is None and lab["reference_push_tier"] is None
    none = reference_labels(sim.graph, sim.canopy, gate=_GateRejecting(set(plain["candidates"])))
    assert none["reference_feasible"] is False and none["target_id"] == first


def test_rule_sheet_is_the_lp_file_and_shares_cluster_min_with_algorithm_1() -> None:
    from agrilogic.solver.ruleset import packaged_dir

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


_OCCLUDED_RIPE = "\n".join([
    "sheet_obj(1,fruit).", "sheet_rigidity(1,rigid).", "sheet_ripe(1).", "sheet_visible(1,6900).",
    "sheet_depth(1,600000).", "sheet_area(1,400).", "sheet_obj(2,leaf).", "sheet_rigidity(2,flexible).",
    "sheet_visible(2,10000).", "sheet_depth(2,500000).", "sheet_area(2,900).", "sheet_occluded(1,2)."])


@pytest.mark.parametrize(("access", "coop"), [
    ("sheet_access(1,9,0). sheet_access_tested.", False),  # the approach alone has access
    ("sheet_access(1,9,3). sheet_access_tested.", True),  # a leaf on 3 of its 9 rays
    ("", True),  # no ray test: the occlusion reading
])
def test_sheet_calls_an_occluded_target_cooperative_only_when_the_approach_alone_has_no_access(
        access: str, coop: bool) -> None:
    from agrilogic.sim.labels import solve_sheet

    solved = solve_sheet(_OCCLUDED_RIPE + "\n" + access)
    assert solved["task"] == "harvest" and solved["ranked"] == [1]
    assert (1 in solved["cooperative"]) is coop
    assert solved["cooperative_occlusion"] == {1}  # the old reading stays readable


def test_issue_example_leaf_over_the_target_with_a_clear_approach_is_not_cooperative() -> None:
    """Seed 42, ripe_leaf_occluded, variant 0 (what ``sim scene --seed 42`` drew before the
    leaves were planted nearer): target 42 behind leaf 43, all 9 access rays of the approach
    alone clear. Built with the blade where it was then (0.09-0.13 m, 0.7-1.2 radii aside)."""
    from agrilogic.sim import situations
    from agrilogic.sim.bundle import build_scene

    mp = pytest.MonkeyPatch()
    mp.setattr(situations, "LEAF_STANDOFF_M", (0.09, 0.13))
    mp.setattr(situations, "LEAF_LATERAL_RADII", (0.7, 1.2))
    try:
        sim = build_scene(42, "ripe_leaf_occluded", 1280, 720, variant=0)
    finally:
        mp.undo()
    try:
        lab = sim.labels
    finally:
        sim.close()
    assert lab["target_id"] == 42 and lab["flexible_occluders"] == [43]
    assert lab["cooperation_occlusion"] is True  # the old label: cooperative
    assert lab["approach_access"] == {"rays": 9, "leaf_blocked": 0, "rigid_blocked": 0, "clear": True}
    assert lab["cooperation"] is False and lab["cooperation_rule"] == "access"


def test_planted_leaf_blocks_the_approach_alone() -> None:
    """A ripe_leaf_occluded draw now needs the push: a leaf lies on the approach's access rays."""
    sim = generate_scene(3, "ripe_leaf_occluded", 320, 180)
    try:
        lab = sim.labels
    finally:
        sim.close()
    assert lab["matches_scenario"] is True and lab["cooperation"] is True
    assert lab["approach_access"]["leaf_blocked"] > 0


def test_gate_screens_the_approach_alone_for_a_target_whose_approach_is_clear() -> None:
    from agrilogic.sim.access import AccessCheck
    from agrilogic.sim.labels import reference_labels

    sim = generate_scene(3, "ripe_leaf_occluded", 320, 180)
    try:
        target = int(sim.labels["target_id"])
        gate = _GateRejecting(set())
        lab = reference_labels(sim.graph, sim.canopy, gate=gate, access={target: AccessCheck(9, 0, 0)})
    finally:
        sim.close()
    assert lab["cooperation"] is False and lab["cooperation_occlusion"] is True
    assert [a.primitive for a in gate.plans[0].actions] == ["approach"]


def test_worst_push_tier_ranks_the_kept_pushes_by_motion_clearing() -> None:
    """An edge start predicted to clear is tier 0, a blade start 1, a push predicted not to clear 2
    (motion/clearing.py clearance_tier); a plan ranks by its worst push; no push is None."""
    from types import SimpleNamespace

    from agrilogic.sim.labels import worst_push_tier
    from motion.screening import ActionResult

    def push(name: str | None, predicted: float | None) -> ActionResult:
        return ActionResult(1, "push", "secondary", "left", 7, push_candidate=name, predicted_clearance=predicted)

    approach = ActionResult(2, "approach", "primary", "right", 3)

    def tier(*actions: ActionResult) -> int | None:
        return worst_push_tier(SimpleNamespace(actions=actions))  # type: ignore[arg-type]

    assert tier(push("away", 0.8), approach) == 0
    assert tier(push("away_blade", 0.8), approach) == 1
    assert tier(push("side_away", 0.8)) == 2  # sideways edge starts are calibrated near zero
    assert tier(push("away", None)) == 2  # no prediction: not predicted to clear
    assert tier(push("away", 0.8), push("up_blade", 0.9)) == 1
    assert tier(approach) is None and tier(push(None, None)) is None
