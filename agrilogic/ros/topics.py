"""Topic names and message types: the decision topics ``bag plan`` writes, and how the input
topics (colour image, depth image, camera info) are picked from a recording.

Picking is by message type first, then by the usual names (a RealSense ``realsense2_camera``
node publishes the ones in :data:`RGB_NAMES` etc.), then by a word in the name (``color``,
``depth``); ``--rgb/--depth/--camera-info TOPIC`` overrides each. Pure Python: no ROS library.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from agrilogic.errors import InputError

IMAGE = "sensor_msgs/msg/Image"
COMPRESSED = "sensor_msgs/msg/CompressedImage"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
IMAGE_TYPES = (IMAGE, COMPRESSED)
STRING = "std_msgs/msg/String"
MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
IMAGE_MARKER = "visualization_msgs/msg/ImageMarker"
JOINT_TRAJECTORY = "trajectory_msgs/msg/JointTrajectory"
JOINT_STATE = "sensor_msgs/msg/JointState"
TF = "tf2_msgs/msg/TFMessage"

#: The usual names, most specific first (realsense2_camera, ROS 2 Humble and later, then older).
RGB_NAMES = ("/camera/color/image_raw", "/camera/camera/color/image_raw", "/camera/color/image_raw/compressed",
             "/camera/camera/color/image_raw/compressed", "/camera/rgb/image_raw", "/color/image_raw")
DEPTH_NAMES = ("/camera/aligned_depth_to_color/image_raw", "/camera/camera/aligned_depth_to_color/image_raw",
               "/camera/aligned_depth_to_color/image_raw/compressedDepth", "/camera/depth/image_rect_raw",
               "/camera/camera/depth/image_rect_raw", "/camera/depth/image_raw", "/depth/image_raw")
INFO_NAMES = ("/camera/color/camera_info", "/camera/camera/color/camera_info", "/camera/rgb/camera_info",
              "/color/camera_info")

#: What ``bag plan`` writes (docs/ros.md, "Topics and frames"): JSON in std_msgs/String, one each.
OUT_SCENE = "/agrilogic/scene_graph"
OUT_FACTS = "/agrilogic/facts"
OUT_PLAN = "/agrilogic/plan"
OUT_VERDICT = "/agrilogic/verdict"
OUT_MARKERS = "/agrilogic/markers"
OUT_BOXES = "/agrilogic/boxes"
OUT_TRAJECTORY = "/agrilogic/trajectory/{side}"
#: What ``sim run --bag`` adds: the camera stream, its calibration, the robot's frames and joints.
SIM_RGB = "/camera/color/image_raw"
SIM_DEPTH = "/camera/aligned_depth_to_color/image_raw"
SIM_INFO = "/camera/color/camera_info"
JOINT_STATES = "/joint_states"
TF_STATIC = "/tf_static"
#: Frames (REP 103/105): the robot's base and the colour camera's optical frame (z forward, x right, y down).
BASE_FRAME = "base_link"
OPTICAL_FRAME = "camera_color_optical_frame"


@dataclass(frozen=True)
class TopicInfo:
    """One topic of a recording: its message type and message count."""

    name: str
    msgtype: str
    count: int


@dataclass(frozen=True)
class InputTopics:
    """The topics ``bag plan`` reads; ``depth_info`` is the depth image's own camera info (optional)."""

    rgb: str
    depth: str
    info: str
    depth_info: str | None = None


def _pick(topics: Mapping[str, TopicInfo], types: Sequence[str], names: Sequence[str], word: str,
          avoid: str | None) -> str | None:
    typed = [t for t in sorted(topics) if topics[t].msgtype in types]
    for name in names:
        if name in typed:
            return name
    worded = [t for t in typed if word in t and (avoid is None or avoid not in t)]
    if worded:
        return worded[0]
    rest = [t for t in typed if avoid is None or avoid not in t]
    return rest[0] if len(rest) == 1 else None


def _given(topics: Mapping[str, TopicInfo], topic: str, types: Sequence[str], flag: str) -> str:
    if topic not in topics:
        raise InputError(topic, f"{flag}: no such topic in the recording (topics: {', '.join(sorted(topics))})")
    if topics[topic].msgtype not in types:
        raise InputError(topic, f"{flag}: a {topics[topic].msgtype} topic, expected {' or '.join(types)}")
    return topic


def select_inputs(topics: Mapping[str, TopicInfo], rgb: str | None = None, depth: str | None = None,
                  info: str | None = None, depth_info: str | None = None, need: bool = True
                  ) -> dict[str, str | None]:
    """The colour, depth and camera-info topics (each given one checked, else picked).

    Returns {"rgb", "depth", "info", "depth_info"} (None where nothing fits; ``need=False``).

    Raises:
        InputError: a given topic is absent or of the wrong type; with ``need``, a role nothing fits.
    """
    out: dict[str, str | None] = {
        "rgb": _given(topics, rgb, IMAGE_TYPES, "--rgb") if rgb else _pick(
            topics, IMAGE_TYPES, RGB_NAMES, "color", "depth"),
        "depth": _given(topics, depth, IMAGE_TYPES, "--depth") if depth else _pick(
            topics, IMAGE_TYPES, DEPTH_NAMES, "depth", None),
        "info": _given(topics, info, (CAMERA_INFO,), "--camera-info") if info else _pick(
            topics, (CAMERA_INFO,), INFO_NAMES, "color", "depth"),
        "depth_info": _given(topics, depth_info, (CAMERA_INFO,), "--depth-camera-info") if depth_info else None,
    }
    if out["rgb"] is not None and out["rgb"] == out["depth"]:
        out["depth"] = None
    if need:
        for role, kind, flag in (("rgb", "colour image", "--rgb"), ("depth", "depth image", "--depth"),
                                 ("info", "camera info", "--camera-info")):
            if out[role] is None:
                types = CAMERA_INFO if role == "info" else f"{IMAGE} or {COMPRESSED}"
                raise InputError("recording", f"no {kind} topic ({types}) found among "
                                 f"{', '.join(sorted(topics)) or 'no topics'}; name one with {flag} TOPIC")
    return out


def trajectory_topic(side: str) -> str:
    """The JointTrajectory topic of one arm (``right`` or ``left``)."""
    return OUT_TRAJECTORY.format(side=side)
