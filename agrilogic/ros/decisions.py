"""A frame's decision (:meth:`agrilogic.ros.pipeline.FrameDecision.to_json`) as ROS 2 messages.

Topics (docs/ros.md, "Topics and frames"), every message stamped like its source frame:

* ``/agrilogic/scene_graph``, ``/agrilogic/facts``, ``/agrilogic/plan``, ``/agrilogic/verdict``:
  JSON documents in ``std_msgs/String``;
* ``/agrilogic/markers`` (``visualization_msgs/MarkerArray``, the camera's optical frame): a sphere
  and a label per object at its ``center_3d``, the ``occluded`` and ``attached_to`` relations as
  lines, the gate's approach and push poses as arrows (moved from the base frame into the optical
  frame with ``T_base_camera``); the first marker deletes the previous frame's;
* ``/agrilogic/boxes`` (``visualization_msgs/ImageMarker``): the 2-D boxes on the image;
* ``/agrilogic/trajectory/right`` and ``.../left`` (``trajectory_msgs/JointTrajectory``): a screened
  plan's joint paths per arm, timed at :data:`JOINT_SPEED_RAD_S` (the simulator's servo limit).
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, NotRequired, TypedDict

import numpy as np

from agrilogic.ros import messages as m
from agrilogic.ros import topics as t

if TYPE_CHECKING:
    from rosbags.typesys.store import Msg

    from agrilogic.scene import CameraJson

#: Joint speed [rad/s] used to time a screened path's waypoints (agrilogic/sim/outcome.py's default).
JOINT_SPEED_RAD_S = 1.0
#: Shortest time between two trajectory points [s].
MIN_STEP_S = 0.05
CLASS_RGBA = {"fruit": (0.9, 0.15, 0.1, 0.8), "leaf": (0.2, 0.75, 0.2, 0.6), "stem": (0.55, 0.35, 0.15, 0.8),
              "pedicel": (0.85, 0.65, 0.2, 0.8)}
UNRIPE_RGBA = (0.45, 0.85, 0.2, 0.8)
RELATION_RGBA = {"occluded": (1.0, 0.55, 0.0, 1.0), "attached_to": (0.7, 0.7, 0.7, 1.0)}
POSE_RGBA = {"approach": (0.1, 0.5, 1.0, 1.0), "push_precontact": (1.0, 0.2, 0.8, 1.0),
             "push_end": (0.6, 0.1, 0.6, 1.0)}


#: An object of a decision's scene JSON: the keys the markers read (the scene schema's, and the
#: optical-frame centre [m] that agrilogic/ros/pipeline.py:place_objects gives a placed one).
_ObjectJson = TypedDict("_ObjectJson", {"class": str, "bbox": list[float], "attributes": NotRequired[list[str]],
                                        "center_3d": NotRequired[list[float]]})


class _GoalJson(TypedDict):
    """A goal pose of a screened action: its label, position [m] and rotation in the base frame B."""

    label: str
    p_base_m: list[float]
    R_base: list[list[float]]


class _ActionJson(TypedDict):
    goals: NotRequired[list[_GoalJson]]


class _MotionJson(TypedDict):
    """The keys the pose markers read of a decision's ``motion`` block (agrilogic/ros/pipeline.py:plan_frame)."""

    T_base_camera: list[list[float]]
    actions: NotRequired[list[_ActionJson]]


def _rgba(obj: _ObjectJson) -> tuple[float, float, float, float]:
    if obj.get("class") == "fruit" and "red" not in obj.get("attributes", []):
        return UNRIPE_RGBA
    rgba = CLASS_RGBA.get(str(obj.get("class")), (0.8, 0.8, 0.8, 0.8))
    return rgba


def _size_m(obj: _ObjectJson, camera: CameraJson) -> float:
    x1, y1, x2, y2 = (float(v) for v in obj["bbox"])
    z = float(obj["center_3d"][2])
    return max(0.005, min(x2 - x1, y2 - y1) * z / float(camera.get("fx", 1.0)))


def object_markers(stamp: int, frame: str, scene: Mapping[str, Any]) -> list[Msg]:
    out = [m.marker(stamp, frame, "", 0, "SPHERE", action="DELETEALL")]
    camera = scene.get("camera", {})
    placed = {int(o["id"]): o for o in scene.get("objects", []) if o.get("center_3d") is not None}
    for oid, o in sorted(placed.items()):
        s = _size_m(o, camera)
        out.append(m.marker(stamp, frame, "objects", oid, "SPHERE", position=o["center_3d"], scale=(s, s, s),
                            rgba=_rgba(o)))
        label = f"{o['class']} {oid}" + (f" ({', '.join(o['attributes'])})" if o.get("attributes") else "")
        above = (o["center_3d"][0], o["center_3d"][1] - s, o["center_3d"][2])
        out.append(m.marker(stamp, frame, "labels", oid, "TEXT_VIEW_FACING", position=above, scale=(0, 0, 0.02),
                            rgba=(1, 1, 1, 1), text=label))
    for k, pred in enumerate(("occluded", "attached_to")):
        pts = [p for r in scene.get("relations", []) if r["predicate"] == pred
               and int(r["subject"]) in placed and int(r["object"]) in placed
               for p in (placed[int(r["subject"])]["center_3d"], placed[int(r["object"])]["center_3d"])]
        if pts:
            out.append(m.marker(stamp, frame, pred, k, "LINE_LIST", scale=(0.003, 0, 0), rgba=RELATION_RGBA[pred],
                                points=pts))
    return out


def pose_markers(stamp: int, frame: str, motion: _MotionJson | None) -> list[Msg]:
    """The gate's goal poses as arrows along the tool axis, ending at the goal, in the optical frame."""
    if not motion:
        return []
    T = np.asarray(motion["T_base_camera"], dtype=float)  # noqa: N806
    r_cb, t_bc = T[:3, :3].T, T[:3, 3]
    out, n = [], 0
    for action in motion.get("actions", []):
        for goal in action.get("goals", []):
            p = r_cb @ (np.asarray(goal["p_base_m"], dtype=float) - t_bc)
            z = r_cb @ np.asarray(goal["R_base"], dtype=float)[:, 2]
            ns = "approach" if goal["label"] == "approach" else "push"
            out.append(m.marker(stamp, frame, ns, n, "ARROW", scale=(0.006, 0.012, 0.015),
                                rgba=POSE_RGBA.get(goal["label"], (1, 1, 1, 1)), points=[p - 0.06 * z, p]))
            n += 1
    return out


def box_marker(stamp: int, frame: str, scene: Mapping[str, Any]) -> Msg:
    pts: list[tuple[float, float]] = []
    cols: list[tuple[float, float, float, float]] = []
    for o in scene.get("objects", []):
        x1, y1, x2, y2 = (float(v) for v in o["bbox"])
        corners = [(x1, y1), (x2, y1), (x2, y2), (x1, y2)]
        for a in range(4):
            pts += [corners[a], corners[(a + 1) % 4]]
            cols += [_rgba(o)[:3] + (1.0,)] * 2
    return m.image_marker(stamp, frame, "boxes", 0, pts, cols)


def _timed(paths: Sequence[np.ndarray]) -> tuple[list[np.ndarray], list[float]]:
    qs: list[np.ndarray] = []
    times: list[float] = []
    for path in paths:
        for q in path:
            if qs:
                step = float(np.max(np.abs(q - qs[-1]))) / JOINT_SPEED_RAD_S
                if step <= 0:
                    continue
                times.append(times[-1] + max(MIN_STEP_S, step))
            else:
                times.append(0.0)
            qs.append(q)
    return qs, times


def trajectories(stamp: int, motion: Mapping[str, Any] | None) -> list[tuple[str, Msg]]:
    """One JointTrajectory per arm that moves in a screened plan: its paths and push segments, in order."""
    if not motion:
        return []
    by_side: dict[str, list[np.ndarray]] = {}
    for action in motion.get("actions", []):
        for key in ("path", "push_segment"):
            if action.get(key):
                by_side.setdefault(action["side"], []).append(np.asarray(action[key]["waypoints_rad"], float))
    out = []
    for side, paths in sorted(by_side.items()):
        qs, times = _timed(paths)
        names = motion["joint_names"][side]
        out.append((t.trajectory_topic(side), m.joint_trajectory(stamp, t.BASE_FRAME, names, qs, times)))
    return out


def decision_messages(decision: Mapping[str, Any]) -> list[tuple[str, Msg]]:
    """(topic, message) of every decision topic for one frame (module docstring)."""
    stamp, frame = int(decision["stamp_ns"]), str(decision["frame_id"])
    scene = decision["scene"]

    def js(value: object) -> Msg:
        return m.string(json.dumps(value, sort_keys=False))

    out = [(t.OUT_SCENE, js(scene)),
           (t.OUT_FACTS, js({"facts": decision["facts"], "asp": decision.get("facts_asp")})),
           (t.OUT_PLAN, js(decision["result"])),
           (t.OUT_VERDICT, js({**decision["verdict"], "feasibility": _feasibility(decision.get("motion"))})),
           (t.OUT_MARKERS, m.marker_array(object_markers(stamp, frame, scene)
                                          + pose_markers(stamp, frame, decision.get("motion")))),
           (t.OUT_BOXES, box_marker(stamp, frame, scene))]
    return out + trajectories(stamp, decision.get("motion"))


def _feasibility(motion: Mapping[str, object] | None) -> dict[str, object] | None:
    if not motion:
        return None
    return {"feasible": motion.get("feasible"), "violations": motion.get("violations", [])}


#: Every decision topic and its type (``bag info`` of an output, and the tests).
DECISION_TYPES = {t.OUT_SCENE: t.STRING, t.OUT_FACTS: t.STRING, t.OUT_PLAN: t.STRING, t.OUT_VERDICT: t.STRING,
                  t.OUT_MARKERS: t.MARKER_ARRAY, t.OUT_BOXES: t.IMAGE_MARKER}
