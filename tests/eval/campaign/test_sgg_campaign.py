"""A campaign driven by a trained scene-graph model (``--perception sgg:CHECKPOINT``), end to end:
train a tiny model, run a trial on it, report the admitted relations' recall.

Each step runs in its own process: torchvision must not be imported after a MuJoCo EGL render
in the same process (docs/perception.md), and other tests of this session render."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("torch")
pytest.importorskip("torchvision")
pytest.importorskip("mujoco")

from perception.data.synthetic import CanopySpec, write_canopies  # noqa: E402


def _agrilogic(*args: str | Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "agrilogic", *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=600, check=False)


def test_a_campaign_on_a_trained_model_logs_its_graph_and_reports_its_recall(tmp_path: Path) -> None:
    write_canopies(tmp_path / "data", range(2), CanopySpec(width=128, height=96))
    model = tmp_path / "model"
    train = _agrilogic("sgg", "train", "--data", tmp_path / "data", "--profile", "tiny", "--steps", "1",
                       "--min-size", "96", "--max-size", "128", "--all-splits", "--out", model, "--quiet",
                       "--device", "cpu")
    assert train.returncode == 0, train.stderr[-2000:]
    run = tmp_path / "run"
    camp = _agrilogic("campaign", "--trials", "1", "--planner", "rules", "--mix", "ripe_leaf_occluded=1",
                      "--perception", f"sgg:{model}", "--arms", "proxy", "--width", "160", "--height", "90",
                      "--out", run, "--no-progress")
    assert camp.returncode == 0, camp.stderr[-2000:]
    (record,) = [json.loads(line) for line in (run / "trials.jsonl").read_text().splitlines()]
    assert record["config"]["perception"] == f"sgg:{model}"
    assert record["scene"]["predicted"] is not None  # the model's own scene graph is logged
    assert "sgg" in record["timing"]["modules"]
    rep = _agrilogic("report", run, "--no-plots", "--json")
    assert rep.returncode == 0, rep.stderr[-2000:]
    report = json.loads(rep.stdout)
    assert report["sgg_recall"] is not None  # scored against the ground truth, not skipped as for gt


def test_a_campaign_on_the_shipped_model_logs_the_predicted_graph(tmp_path: Path) -> None:
    pytest.importorskip("efficientnet_lite_pytorch")
    run = tmp_path / "run"
    camp = _agrilogic("campaign", "--trials", "2", "--planner", "rules", "--mix", "ripe_leaf_occluded=1,ripe_free=1",
                      "--perception", "sgg", "--arms", "proxy", "--out", run, "--no-progress")
    assert camp.returncode == 0, camp.stderr[-2000:]
    records = [json.loads(line) for line in (run / "trials.jsonl").read_text().splitlines()]
    assert len(records) == 2 and all(r["config"]["perception"] == "sgg" for r in records)
    for r in records:
        predicted = r["scene"]["predicted"]
        assert predicted["perception"]["model"] == "sim-motifs" and predicted["objects"]
        assert any("gt_id" in o for o in predicted["objects"])  # detections matched to the simulated parts
        assert r["scene"]["ground_truth"]["objects"]  # logged beside the ground truth
