"""``campaign --bag``: every trial also as ROS 2 recordings, RUN/trials/<pair>/bag/<planner>/,
read back with the independent reader (mcap-ros2-support)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from agrilogic.ros.decisions import DECISION_TYPES
from agrilogic.ros.trial_bag import record_decision, write_trial_bags

CAMERA = {"width": 32, "height": 18, "fx": 16.0, "fy": 16.0, "cx": 15.5, "cy": 8.5,
          "T_base_camera": [[0, 0, 1, 0.1], [-1, 0, 0, 0], [0, -1, 0, 1.12], [0, 0, 0, 1]]}
SCENE = {"scene_id": "s", "camera": CAMERA, "relations": [],
         "objects": [{"id": 1, "class": "fruit", "bbox": [10, 5, 14, 9], "attributes": ["red"],
                      "center_3d": [0.0, 0.0, 0.6]}]}
PLAN = {"task": "harvest", "target_id": 1, "cooperation": False, "actions": [{"primitive": "approach"}]}
CAMERA_TOPICS = {"/camera/color/image_raw", "/camera/aligned_depth_to_color/image_raw", "/camera/color/camera_info"}


def _record(label: str, plan: dict[str, Any] | None, violations: list[dict[str, Any]]) -> dict[str, Any]:
    return {"config": {"planner": label, "label": label}, "plan": plan,
            "failure": None if plan else {"stage": "verify"},
            "attempts": [{"index": 0, "violations": violations}], "facts": {"admitted": ["obj(1,fruit)"]},
            "feasibility": {"checked": plan is not None, "feasible": plan is not None},
            "execution": {"executed": False, "outcome": None}, "flags": {"psr": plan is not None}}


def test_a_record_becomes_the_decision_topics_content() -> None:
    error = {"category": "precondition", "severity": "error", "code": "target_missing", "message": "m"}
    warning = {"category": "fact", "severity": "warning", "code": "w", "message": "m"}
    ok = record_decision(_record("rules", PLAN, [warning]), SCENE, "obj(1,fruit).", 5)
    assert ok["verdict"]["accepted"] and ok["verdict"]["valid"] and ok["verdict"]["violations"] == [warning]
    assert ok["result"]["plan"] == PLAN and ok["facts_asp"] == "obj(1,fruit)." and ok["stamp_ns"] == 5
    bad = record_decision(_record("asp", None, [error]), SCENE, "", 5)
    assert not bad["verdict"]["accepted"] and not bad["verdict"]["valid"] and bad["result"]["failure"]


def test_one_recording_per_planner_read_back_independently(tmp_path: Path,
                                                           read_back: Callable[[Path], list[Any]]) -> None:
    rgb = np.zeros((18, 32, 3), np.uint8)
    rgb[:, :, 1] = 200
    depth = np.full((18, 32), 0.6, np.float32)
    records = [_record("rules", PLAN, []), _record("llm-free", None, [])]
    paths = write_trial_bags(tmp_path, rgb, depth, CAMERA, SCENE, "obj(1,fruit).", records)
    assert paths == [tmp_path / "bag" / "rules", tmp_path / "bag" / "llm-free"]
    messages = read_back(paths[0])
    assert Counter(topic for topic, _, _ in messages) == dict.fromkeys(
        CAMERA_TOPICS | set(DECISION_TYPES) | {"/tf_static"}, 1)
    decoded = {topic: msg for topic, _, msg in messages}
    assert json.loads(decoded["/agrilogic/plan"].data)["plan"] == PLAN
    sphere = next(mk for mk in decoded["/agrilogic/markers"].markers if mk.ns == "objects")
    assert (sphere.id, sphere.pose.position.z) == (1, 0.6)
    other = {topic: msg for topic, _, msg in read_back(paths[1])}
    assert json.loads(other["/agrilogic/verdict"].data)["accepted"] is False
    before = (paths[0] / "rules.mcap").stat().st_mtime_ns
    write_trial_bags(tmp_path, rgb, depth, CAMERA, SCENE, "", records)  # a resumed trial keeps what is there
    assert (paths[0] / "rules.mcap").stat().st_mtime_ns == before


def test_campaign_bag_writes_each_trial_as_recordings(tmp_path: Path, read_back: Callable[[Path], list[Any]]) -> None:
    pytest.importorskip("mujoco")
    run = tmp_path / "run"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-m", "agrilogic", "campaign", "--trials", "1", "--planner", "rules",
                           "--mix", "ripe_leaf_occluded=1", "--arms", "proxy", "--no-execute", "--width", "160",
                           "--height", "90", "--out", str(run), "--no-progress", "--bag"],
                          capture_output=True, text=True, env=env, timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    (record,) = [json.loads(line) for line in (run / "trials.jsonl").read_text().splitlines()]
    bag = run / "trials" / record["config"]["pair"] / "bag" / "rules"
    messages = read_back(bag)
    assert {topic for topic, _, _ in messages} == CAMERA_TOPICS | set(DECISION_TYPES) | {"/tf_static"}
    decoded = {topic: msg for topic, _, msg in messages}
    assert json.loads(decoded["/agrilogic/plan"].data)["plan"] == record["plan"]
    image = decoded["/camera/color/image_raw"]
    assert (image.width, image.height, image.encoding) == (160, 90, "rgb8")
    assert "bag" not in json.loads((run / "campaign.json").read_text())["trial"]  # output only, not the trial


def test_an_executed_trial_carries_the_joints(tmp_path: Path, read_back: Callable[[Path], list[Any]]) -> None:
    pytest.importorskip("mujoco")
    pytest.importorskip("pinocchio")
    run = tmp_path / "run"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1"}
    done = subprocess.run([sys.executable, "-m", "agrilogic", "campaign", "--trials", "1", "--planner", "rules",
                           "--mix", "ripe_leaf_occluded=1", "--width", "160", "--height", "90", "--out", str(run),
                           "--no-progress", "--bag"], capture_output=True, text=True, env=env, timeout=900, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    (record,) = [json.loads(line) for line in (run / "trials.jsonl").read_text().splitlines()]
    assert record["execution"]["executed"], record["execution"]
    messages = read_back(run / "trials" / record["config"]["pair"] / "bag" / "rules")
    counts = Counter(topic for topic, _, _ in messages)
    assert counts["/joint_states"] == counts["/tf"] > 10
    static = {tf.child_frame_id for topic, _, msg in messages if topic == "/tf_static" for tf in msg.transforms}
    assert {"camera_color_optical_frame", "link_torso_5"} <= static
    verdict = next(json.loads(msg.data) for topic, _, msg in messages if topic == "/agrilogic/verdict")
    assert verdict["outcome"] == record["execution"]["outcome"]
