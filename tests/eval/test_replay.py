"""Interventional replay: a perception that misses (or invents) exactly the target's occluded
FACT makes a cooperation flip; the oracle replay recovers the decision on ground-truth FACTs and
the counterfactual edit resolves the flip."""

from __future__ import annotations

import copy
import json
import os
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval import trial_run  # noqa: E402
from agrilogic.eval.campaign import LOG_NAME, Campaign, TrialLog, run_campaign  # noqa: E402
from agrilogic.eval.campaign_log import load_campaign  # noqa: E402
from agrilogic.eval.replay import counterfactual_replay, edit_scene, oracle_replay, replay_run  # noqa: E402
from agrilogic.eval.trial_spec import PlannerSpec, TrialConfig  # noqa: E402

# one leaf-occluded ripe fruit (made a missed cooperation), one free ripe fruit (an unnecessary one)
MIX = "ripe_leaf_occluded=1,ripe_free=1"
CFG = TrialConfig(perception="noise:perfect", mix=MIX, width=160, height=90, arms="proxy")


def faulty_perception(cfg: TrialConfig, spec: Any, sim: Any, image_path: Any) -> dict[str, Any]:
    """The ground truth, except for the reference target's occluded FACT: dropped where the
    truth has one, invented (a leaf in front) where it has none."""
    raw = copy.deepcopy(sim.graph)
    target = sim.labels["target_id"]
    leaves = [o["id"] for o in raw["objects"] if o["class"] == "leaf"]
    occluded = [r for r in raw["relations"] if r["subject"] == target and r["predicate"] == "occluded"]
    if any(r["object"] in leaves for r in occluded):
        raw["relations"] = [r for r in raw["relations"] if not (r["subject"] == target
                                                               and r["predicate"] == "occluded")]
    else:
        leaf = leaves[0]
        raw["relations"] = [r for r in raw["relations"] if {r["subject"], r["object"]} != {target, leaf}]
        raw["relations"].append({"subject": target, "predicate": "occluded", "object": leaf, "score": 1.0})
    for o in raw["objects"]:
        o["gt_id"] = o["id"]
    return raw


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("replay")
    mp = pytest.MonkeyPatch()
    mp.setattr(trial_run, "perceive", faulty_perception)
    try:
        run_campaign(Campaign(2, (PlannerSpec("rules"), PlannerSpec("asp")), CFG, seed=5), out, progress=False)
    finally:
        mp.undo()
    return out


def records(run: Path, label: str) -> list[dict[str, Any]]:
    """The planner's two records: the leaf-occluded trial first, then the free one."""
    mine = [r for r in TrialLog(run / LOG_NAME).records() if r["config"]["label"] == label]
    return sorted(mine, key=lambda r: r["config"]["scenario"] != "ripe_leaf_occluded")


def test_the_faulty_perception_makes_both_kinds_of_flip(run: Path) -> None:
    missed, unnecessary = records(run, "rules")
    assert missed["reference"]["cooperation"] and not missed["plan"]["cooperation"]
    assert not unnecessary["reference"]["cooperation"] and unnecessary["plan"]["cooperation"]
    assert missed["occlusion_evidence"] == {"ground_truth": True, "admitted": False}
    assert unnecessary["occlusion_evidence"] == {"ground_truth": False, "admitted": True}


def test_edit_scene_adds_the_missing_and_removes_the_false_fact(run: Path) -> None:
    missed, unnecessary = records(run, "rules")
    scene, edits, kind = edit_scene(missed)
    target = missed["reference"]["target_id"]
    assert kind == "missed" and edits and all(e.startswith("add rel(") for e in edits)
    assert any(r["subject"] == target and r["predicate"] == "occluded" for r in scene["relations"])
    scene, edits, kind = edit_scene(unnecessary)
    target = unnecessary["plan"]["target_id"]
    assert kind == "unnecessary" and edits == [f"remove rel({target},occluded,{e.split(',')[-1][:-1]})"
                                                for e in edits]
    assert not any(r["subject"] == target and r["predicate"] == "occluded" for r in scene["relations"])


def test_counterfactual_replay_resolves_both_flips(run: Path) -> None:
    rows = counterfactual_replay(records(run, "rules"))
    assert [(r.kind, r.deductive, r.observed, r.resolved) for r in rows] == [
        ("missed", "missing_fact", "missing_fact", True), ("unnecessary", "false_fact", "false_fact", True)]


def test_oracle_replay_recovers_cooperation_and_reproduces_the_log(run: Path) -> None:
    rows = oracle_replay(records(run, "rules"))
    assert all(r.reproduced for r in rows)  # re-planning the admitted FACTs gives the logged decision
    assert [r.logged_agrees["cooperation"] for r in rows] == [False, False]
    assert [r.oracle_agrees["cooperation"] for r in rows] == [True, True]


def test_replay_run_writes_the_summary(run: Path, tmp_path: Path) -> None:
    summary = replay_run(run, tmp_path)
    part = summary["planners"]["rules"]
    assert part["logged_cooperation"] == [0, 2] and part["oracle_cooperation"] == [2, 2]
    assert part["flips"] == 2 and part["flips_resolved"] == 2 and part["reproduced"] == [2, 2]
    assert "asp" in summary["planners"]
    saved = json.loads((tmp_path / "replay.json").read_text())
    assert saved["replay_version"] == 1 and len(saved["flips"]) == summary["planners"]["asp"]["flips"] + 2
    md = (tmp_path / "replay.md").read_text()
    assert "| rules | 2 |" in md and "MC" in md and "UCM" in md
    load_campaign(run / LOG_NAME)  # the log stays a valid campaign


def test_a_confidence_run_replays_its_reobserve_decisions(tmp_path: Path) -> None:
    cfg = TrialConfig(perception="noise:paper_sgdet", mix="ripe_leaf_occluded=1,ripe_free=1,dense_unripe=1",
                      width=160, height=90, arms="proxy", confidence="reobserve",
                      constants=("confidence_band=1000",))
    run_campaign(Campaign(3, (PlannerSpec("rules"), PlannerSpec("asp")), cfg, seed=1), tmp_path, progress=False)
    logged = TrialLog(tmp_path / LOG_NAME).records()
    assert any(r["confidence"]["outcome"] == "re-observe" for r in logged)
    rows = oracle_replay(logged)
    assert rows and all(row.reproduced for row in rows)  # the replay withholds the same plans


def test_a_logged_target_on_a_perceived_graph_agrees_by_its_ground_truth_id():
    from agrilogic.eval.replay import _agrees

    ref = {"task": "harvest", "cooperation": True, "target_id": 4}
    assert not _agrees(("harvest", True, 904), ref)["decision"]  # perceived id, read as is
    assert _agrees(("harvest", True, 904), ref, {"904": "4"})["decision"]
    assert not _agrees(("harvest", True, 7), ref, {"7": "false:7"})["target"]  # a false detection
