"""The counterfactual replay: the faulty perception (conftest.py) makes both kinds of cooperation flip,
the suspected FACT edit undoes each, and re-planning on the edited FACTs resolves both."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.records.log_writer import LOG_NAME, TrialLog  # noqa: E402
from agrilogic.eval.replay.counterfactual import counterfactual_replay, edit_scene  # noqa: E402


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
