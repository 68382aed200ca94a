"""``sim run --bag``: the trial as a recording, read back with the independent reader
(mcap-ros2-support; rosbags wrote it): topic list and counts, the images as recorded (rgb8,
16UC1 mm, and 32FC1 m as the option), the camera info, /tf_static with the camera and the
robot's fixed links, /joint_states during execution, a decoded plan and a decoded marker."""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from agrilogic.ros.decisions import DECISION_TYPES

CAMERA_TOPICS = {"/camera/color/image_raw", "/camera/aligned_depth_to_color/image_raw", "/camera/color/camera_info"}


def _matrix(tf: Any) -> np.ndarray:
    q, p = tf.transform.rotation, tf.transform.translation
    x, y, z, w = q.x, q.y, q.z, q.w
    m = np.eye(4)
    m[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    m[:3, 3] = [p.x, p.y, p.z]
    return m


def test_the_trial_recording_read_back_independently(trial: Any,
                                                     read_back: Callable[[Path], list[tuple[str, int, Any]]]) -> None:
    from agrilogic.sim.bundle import read_bundle

    messages = read_back(trial.bag)
    counts = Counter(topic for topic, _, _ in messages)
    assert set(counts) == CAMERA_TOPICS | set(DECISION_TYPES) | {"/tf_static", "/tf", "/joint_states"}
    assert all(counts[x] == 1 for x in CAMERA_TOPICS | set(DECISION_TYPES) | {"/tf_static"})
    assert counts["/joint_states"] == counts["/tf"] > 10  # 50 Hz during the execution
    first = {topic: msg for topic, _, msg in reversed(messages)}
    bundle = read_bundle(trial.bundle)

    rgb = first["/camera/color/image_raw"]
    assert (rgb.encoding, rgb.width, rgb.height, rgb.header.frame_id) == ("rgb8", 320, 180,
                                                                          "camera_color_optical_frame")
    assert np.array_equal(np.frombuffer(bytes(rgb.data), np.uint8).reshape(180, 320, 3), np.asarray(bundle.rgb))
    depth = first["/camera/aligned_depth_to_color/image_raw"]
    assert (depth.encoding, depth.step) == ("16UC1", 640)
    mm = np.frombuffer(bytes(depth.data), "<u2").reshape(180, 320)
    assert np.array_equal(mm, np.clip(np.rint(np.asarray(bundle.depth_m) * 1000), 0, 65535).astype(np.uint16))
    info, camera = first["/camera/color/camera_info"], bundle.scene["camera"]
    assert list(info.k) == [camera["fx"], 0, camera["cx"], 0, camera["fy"], camera["cy"], 0, 0, 1]

    static = {tf.child_frame_id: tf for tf in first["/tf_static"].transforms}
    assert {tf.header.frame_id for tf in static.values()} == {"base_link"}
    assert np.allclose(_matrix(static["camera_color_optical_frame"]), camera["T_base_camera"], atol=1e-9)
    assert {"link_torso_5", "link_head_2"} <= set(static)  # and the URDF's links that do not move
    moving = {tf.child_frame_id for topic, _, msg in messages if topic == "/tf" for tf in msg.transforms}
    assert moving and not moving & set(static)  # a link is either fixed or moving, never both

    joints = [(ns, msg) for topic, ns, msg in messages if topic == "/joint_states"]
    assert all(len(msg.name) == 14 == len(msg.position) for _, msg in joints)
    assert [ns for ns, _ in joints] == sorted(ns for ns, _ in joints) and joints[0][0] > messages[0][1]
    assert not np.allclose(joints[0][1].position, joints[-1][1].position)  # the arms moved

    plan = json.loads(first["/agrilogic/plan"].data)
    assert plan["plan"] == json.loads(trial.plan.read_text())
    verdict = json.loads(first["/agrilogic/verdict"].data)
    assert verdict["valid"] is True and verdict["execution"]["outcome"] == verdict["outcome"]
    scene = json.loads(first["/agrilogic/scene_graph"].data)
    spheres = {mk.id: mk for mk in first["/agrilogic/markers"].markers if mk.ns == "objects"}
    placed = {o["id"]: o for o in scene["objects"] if o.get("center_3d") is not None}
    assert spheres and set(spheres) == set(placed)
    some = min(spheres)
    p = spheres[some].pose.position
    assert [p.x, p.y, p.z] == pytest.approx(placed[some]["center_3d"])


def test_32fc1_depth_is_the_option_in_metres(trial: Any, tmp_path: Path,
                                            read_back: Callable[[Path], list[tuple[str, int, Any]]]) -> None:
    from agrilogic.ros.sim_bag import write_trial
    from agrilogic.sim.bundle import read_bundle

    bundle = read_bundle(trial.bundle)
    plan = json.loads(trial.plan.read_text())
    out = write_trial(tmp_path / "f32", bundle, bundle.scene, plan, {"outcome": "success_safe"}, None, [], 0.0,
                      "32FC1")
    depth = next(msg for topic, _, msg in read_back(out) if topic == "/camera/aligned_depth_to_color/image_raw")
    assert (depth.encoding, depth.step) == ("32FC1", 4 * 320)
    assert np.array_equal(np.frombuffer(bytes(depth.data), "<f4").reshape(180, 320), np.asarray(bundle.depth_m))
