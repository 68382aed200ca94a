"""The campaign every replay test of this folder reads (``run``): two trials, rules and asp, under
a perception that misses (or invents) exactly the reference target's occluded FACT, so each
planner logs one missed and one unnecessary cooperation. Run once per session."""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from agrilogic.eval.campaign.definition import Campaign  # noqa: E402
from agrilogic.eval.campaign.runner import run_campaign  # noqa: E402
from agrilogic.eval.trial import run as trial_run  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig  # noqa: E402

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


@pytest.fixture(scope="session")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("mujoco")
    out = tmp_path_factory.mktemp("replay")
    mp = pytest.MonkeyPatch()
    mp.setattr(trial_run, "perceive", faulty_perception)
    try:
        run_campaign(Campaign(2, (PlannerSpec("rules"), PlannerSpec("asp")), CFG, seed=5), out, progress=False)
    finally:
        mp.undo()
    return out
