"""``campaign --relations learned|geometric|fused``: the option reaches the trial's perception step.

The campaign runs in its own process (torchvision must not be imported after a MuJoCo EGL render
in the same process, docs/perception.md)."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.campaign.cli import add_campaign_parser
from agrilogic.eval.campaign.commands import campaign_from_args
from agrilogic.eval.trial.spec import TrialConfig


def _campaign(tmp_path: Path, *argv: str) -> TrialConfig:
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_campaign_parser(parser.add_subparsers(dest="command"))
    return campaign_from_args(parser.parse_args(["campaign", "--out", str(tmp_path / "c"), *argv])).trial


def test_sgg_relations_default_to_fused_and_learned_leaves_the_trial_definition_as_before(tmp_path: Path) -> None:
    trial = _campaign(tmp_path, "--perception", "sgg")
    assert trial.relations == "fused" and trial.to_json()["relations"] == "fused"  # the shipped default
    learned = _campaign(tmp_path, "--perception", "sgg", "--relations", "learned")
    assert learned.relations == "learned"
    assert "relations" not in learned.to_json()  # runs made before the option resume unchanged
    assert _campaign(tmp_path, "--perception", "gt").relations == "learned"  # no model, no relation source
    assert "relations" not in _campaign(tmp_path, "--perception", "noise:paper_sgdet").to_json()


def test_depth_relations_need_a_scene_graph_model(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="give --perception sgg"):
        _campaign(tmp_path, "--perception", "gt", "--relations", "geometric")


@pytest.mark.parametrize("source", ["geometric"])
def test_a_campaign_perceives_with_the_depth_relations(tmp_path: Path, source: str) -> None:
    pytest.importorskip("torch")
    pytest.importorskip("mujoco")
    pytest.importorskip("efficientnet_lite_pytorch")
    run = tmp_path / "run"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1"}
    camp = subprocess.run([sys.executable, "-m", "agrilogic", "campaign", "--trials", "1", "--planner", "rules",
                           "--mix", "ripe_leaf_occluded=1", "--perception", "sgg", "--relations", source,
                           "--arms", "proxy", "--no-execute", "--out", str(run), "--no-progress"],
                          capture_output=True, text=True, env=env, timeout=600, check=False)
    assert camp.returncode == 0, camp.stderr[-2000:]
    (record,) = [json.loads(line) for line in (run / "trials.jsonl").read_text().splitlines()]
    predicted = record["scene"]["predicted"]
    assert predicted["perception"]["relations"] == source
    assert json.loads((run / "campaign.json").read_text())["trial"]["relations"] == source
    assert predicted["relations"]  # relations came from the boxes and the rendered depth
    assert all(r["score"] == 1.0 for r in predicted["relations"])  # geometric relations hold or not
