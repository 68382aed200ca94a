"""A decision as messages: the JSON topics, markers in the optical frame, boxes, trajectories."""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import pytest

from agrilogic.ros.decisions import DECISION_TYPES, decision_messages

STAMP = 1_767_225_600 * 10**9 + 5


def _decision(motion: dict[str, Any] | None = None) -> dict[str, Any]:
    scene = {"scene_id": "frame-000001", "camera": {"width": 320, "height": 180, "fx": 160.0, "fy": 160.0,
                                                    "cx": 160.0, "cy": 90.0},
             "objects": [{"id": 1, "class": "fruit", "bbox": [150, 80, 170, 100], "attributes": ["red"],
                          "center_3d": [0.0, 0.0, 0.5]},
                         {"id": 2, "class": "leaf", "bbox": [140, 70, 200, 110], "attributes": [],
                          "center_3d": [0.05, 0.0, 0.45]},
                         {"id": 3, "class": "stem", "bbox": [0, 0, 10, 180], "attributes": []}],  # no depth
             "relations": [{"subject": 1, "predicate": "occluded", "object": 2},
                           {"subject": 1, "predicate": "attached_to", "object": 3}]}
    return {"stamp_ns": STAMP, "frame_id": "camera_color_optical_frame", "scene": scene, "facts": {"objects": []},
            "facts_asp": "obj(1,fruit).", "result": {"planner": "rules", "plan": {"task": "harvest"}},
            "verdict": {"accepted": True, "valid": True, "violations": []}, "motion": motion}


def _by_topic(decision: dict[str, Any]) -> dict[str, Any]:
    return dict(decision_messages(decision))


def test_the_json_topics_and_their_stamps() -> None:
    msgs = _by_topic(_decision())
    assert set(msgs) == set(DECISION_TYPES)
    assert json.loads(msgs["/agrilogic/plan"].data)["plan"] == {"task": "harvest"}
    assert json.loads(msgs["/agrilogic/facts"].data)["asp"] == "obj(1,fruit)."
    assert json.loads(msgs["/agrilogic/verdict"].data)["feasibility"] is None
    assert all(msg.__msgtype__ == DECISION_TYPES[t] for t, msg in msgs.items())


def test_markers_objects_relations_in_the_optical_frame() -> None:
    markers = _by_topic(_decision())["/agrilogic/markers"].markers
    assert markers[0].action == markers[0].DELETEALL
    spheres = {mk.id: mk for mk in markers if mk.ns == "objects"}
    assert sorted(spheres) == [1, 2]  # the stem has no depth: no sphere
    p = spheres[1].pose.position
    assert (p.x, p.y, p.z) == (0.0, 0.0, 0.5)
    assert spheres[1].header.frame_id == "camera_color_optical_frame"
    assert (spheres[1].header.stamp.sec, spheres[1].header.stamp.nanosec) == (1_767_225_600, 5)
    assert spheres[1].scale.x == pytest.approx(20 * 0.5 / 160.0)
    lines = {mk.ns: mk for mk in markers if mk.type == mk.LINE_LIST}
    assert list(lines) == ["occluded"]  # attached_to's object has no 3-D position
    assert [(q.x, q.z) for q in lines["occluded"].points] == [(0.0, 0.5), (0.05, 0.45)]


def test_boxes_are_four_lines_per_object() -> None:
    boxes = _by_topic(_decision())["/agrilogic/boxes"]
    assert len(boxes.points) == 3 * 8 and len(boxes.outline_colors) == 24
    assert (boxes.points[0].x, boxes.points[0].y, boxes.points[1].x) == (150.0, 80.0, 170.0)


def test_gate_poses_move_into_the_optical_frame_and_paths_become_trajectories() -> None:
    T = np.eye(4)  # noqa: N806
    T[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]  # optical z = base x, optical x = base -y
    T[:3, 3] = [0.1, 0.0, 1.0]
    goal = {"label": "approach", "p_base_m": [0.6, -0.05, 1.0], "R_base": T[:3, :3].tolist()}
    motion = {"feasible": True, "violations": [], "T_base_camera": T.tolist(),
              "joint_names": {"right": [f"r{i}" for i in range(7)], "left": [f"l{i}" for i in range(7)]},
              "actions": [{"side": "right", "goals": [goal], "path": {"waypoints_rad": [[0.0] * 7, [0.5] + [0.0] * 6]},
                           "push_segment": {"waypoints_rad": [[0.5] + [0.0] * 6, [0.5, 0.02] + [0.0] * 5]}}]}
    msgs = _by_topic(_decision(motion))
    arrows = [mk for mk in msgs["/agrilogic/markers"].markers if mk.ns == "approach"]
    tip = arrows[0].points[1]
    assert (tip.x, tip.y, tip.z) == pytest.approx((0.05, 0.0, 0.5))
    tail = arrows[0].points[0]
    assert tail.z == pytest.approx(0.44)  # 6 cm back along the tool axis (optical z here)
    traj = msgs["/agrilogic/trajectory/right"]
    assert "/agrilogic/trajectory/left" not in msgs
    assert traj.joint_names == [f"r{i}" for i in range(7)] and traj.header.frame_id == "base_link"
    times = [p.time_from_start.sec + p.time_from_start.nanosec / 1e9 for p in traj.points]
    assert times == pytest.approx([0.0, 0.5, 0.55])  # 0.5 rad at 1 rad/s; the 0.02 rad step is the 0.05 s floor
    assert json.loads(msgs["/agrilogic/verdict"].data)["feasibility"] == {"feasible": True, "violations": []}
