"""agrilogic.eval.trial.observe: imperfect perception places what it perceived, in the record."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.records.log import record_from_json, record_validator  # noqa: E402
from agrilogic.eval.trial.run import run_trial  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig, TrialSpec  # noqa: E402

SMALL = {"width": 160, "height": 90}
PROXY_GT = TrialConfig(perception="gt", arms="proxy", **SMALL)


def spec(scenario: str, index: int = 0, seed: int = 7) -> TrialSpec:
    return TrialSpec(index, f"t{index:04d}", seed, scenario)


def test_noise_perception_places_what_it_perceived() -> None:
    cfg = TrialConfig(perception="noise:paper_sgdet", arms="proxy", **SMALL)
    (r,) = run_trial(spec("dense_unripe", seed=11), cfg, [PlannerSpec("rules")])
    record_validator()(r)
    pred, gt = r["scene"]["predicted"], r["scene"]["ground_truth"]
    assert pred is not None and r["config"]["gates"]["k_rel"] == 100
    assert all("center_3d" in o and "depth" in o for o in pred["objects"])
    gt_ids = {o["id"] for o in gt["objects"]}
    assert {o["id"] for o in pred["objects"] if "gt_id" in o} <= gt_ids
    assert r["facts"]["admitted"] != r["facts"]["ground_truth"]
    record_from_json(r)


def test_why_not_names_the_scenario_or_the_gate_codes() -> None:
    from agrilogic.eval.trial.observe import why_not

    harvest_coop = ("harvest", True)
    assert why_not({"task": "idle", "cooperation": False}, harvest_coop) == \
        "another scenario: idle without cooperation"
    failing = {"task": "harvest", "cooperation": True, "reference_feasible": False,
               "candidates_tried": 2, "infeasible_candidates": [["ik_unreachable"], ["joint_limits"]]}
    assert why_not(failing, harvest_coop) == "the first candidate fails the gate: ik_unreachable"
    later = dict(failing, reference_feasible=True, infeasible_candidates=[["collision_rigid"]])
    assert why_not(later, harvest_coop) == "the first candidate fails the gate: collision_rigid"
    assert why_not(dict(failing, reference_feasible=True, candidates_tried=1), harvest_coop) == ""
    assert why_not({"task": "harvest", "cooperation": True}, harvest_coop) == ""  # no gate


def test_every_draw_and_cart_stop_says_why_it_was_not_kept() -> None:
    """ripe_stem_occluded seed 7 with the embedded arms at 160x90: the first canopy's
    reference fails the gate at the default stop and at every cart stop, the second passes
    from a stop; the record keeps both draws and every stop with its reason."""
    pytest.importorskip("pinocchio")
    cfg = TrialConfig(perception="gt", arms="robot", execute=False, **SMALL)
    (r,) = run_trial(spec("ripe_stem_occluded", seed=7), cfg, [PlannerSpec("rules")])
    record_validator()(r)
    ref = r["reference"]
    first, last = ref["draws"][0], ref["draws"][-1]
    assert ref["redraws_infeasible"] == 1 and len(ref["draws"]) == 2
    assert first["why"].startswith("the first candidate fails the gate: ") and first["stops"]
    assert all(not s["kept"] and s["why"] for s in first["stops"])
    assert last["why"] == "" and last["stops"][-1]["kept"]
    kept = {k: v for k, v in last["stops"][-1].items() if k not in ("kept", "why")}
    assert kept == ref["placement"]
    assert ref["placements_tried"] == sum(len(d["stops"]) for d in ref["draws"])


def test_a_draw_with_no_room_for_the_planted_situation_is_re_drawn_and_recorded() -> None:
    """ripe_leaf_occluded seed 182, proxy arms: variant 0 cannot be planted (the row's trusses
    fill the central plant's band); the trial draws variant 1 instead of aborting its campaign
    (campaign seed 13's trial 29 stopped on such a draw with "densities: no room left ...")."""
    (r,) = run_trial(spec("ripe_leaf_occluded", seed=182), PROXY_GT, [PlannerSpec("rules")])
    record_validator()(r)
    ref = r["reference"]
    assert ref["redraws"] == 1 and ref["redraws_infeasible"] == 0
    first, kept = ref["draws"]
    assert first["variant"] == 0 and first["stops"] == []
    assert first["why"].startswith("unplantable: no room on the central plant")
    assert kept == {"variant": 1, "why": "", "stops": []}
    assert r["scene"]["ground_truth"]["sim"]["variant"] == 1


def test_cart_push_parks_for_a_push_that_ranks_better() -> None:
    """ripe_leaf_occluded seed 3 with the embedded arms at 160x90: at the default stop the reference
    plan passes the gate, but its push is predicted not to clear (clearance tier 2). Under
    ``--cart reach`` the cart stays there; under ``--cart push`` it moves to the first stop whose
    reference plan passes with a better-ranked push (here tier 1: a start inside the leaf's box
    predicted to clear)."""
    pytest.importorskip("pinocchio")
    runs = {}
    for cart in ("reach", "push"):
        cfg = TrialConfig(perception="gt", arms="robot", execute=False, cart=cart, **SMALL)
        (r,) = run_trial(spec("ripe_leaf_occluded", seed=3), cfg, [PlannerSpec("rules")])
        record_validator()(r)
        runs[cart] = r
    reach, push = runs["reach"]["reference"], runs["push"]["reference"]
    assert reach["cooperation"] and reach["feasible"] and reach["push_tier"] == 2
    assert reach["placement"] is None and reach["draws"][-1]["stops"] == []
    assert push["cooperation"] and push["feasible"] and push["push_tier"] == 1
    kept = push["draws"][-1]["stops"][-1]
    assert kept["kept"] and {k: v for k, v in kept.items() if k not in ("kept", "why")} == push["placement"]
    assert runs["push"]["config"]["cart"] == "push" and "cart" not in runs["reach"]["config"]
    # the stop moved the row, so the gate screened the planner's plan on another scene
    assert runs["push"]["scene"]["ground_truth"]["sim"]["placement_m"] != [0.0, 0.0]


def test_push_why_says_what_the_stop_lacked() -> None:
    from agrilogic.eval.trial.observe import push_why

    assert push_why({"reference_push_tier": None}) == "no push in the reference plan here"
    assert push_why({"reference_push_tier": 1}) == "the push would start inside the leaf's box"
    assert push_why({"reference_push_tier": 2}) == "the push is predicted not to clear"
    assert push_why({"reference_push_tier": 0}) == "the push is no better here"
