"""ROS 2 message values built with rosbags' type store (ROS 2 Humble definitions, which Jazzy shares
for every type used here), and their CDR serialisation: the one place that knows the field lists.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from agrilogic.errors import InputError

if TYPE_CHECKING:  # rosbags (the 'ros' extra) types its store and its generated message classes
    from rosbags.typesys.store import Msg, MsgType, Typestore


@lru_cache(maxsize=1)
def typestore() -> Typestore:
    """The ROS 2 Humble type store (the ``ros`` extra)."""
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise InputError("rosbags", "writing recordings needs the 'ros' extra: pip install 'agrilogic[ros]'") from None
    return get_typestore(Stores.ROS2_HUMBLE)


def _t(name: str) -> type[MsgType]:
    return typestore().types[name]


def serialize(msg: Msg) -> bytes:
    return bytes(typestore().serialize_cdr(msg, msg.__msgtype__))


def time_msg(stamp_ns: int) -> Msg:
    return _t("builtin_interfaces/msg/Time")(sec=int(stamp_ns // 10**9), nanosec=int(stamp_ns % 10**9))


def duration_msg(seconds: float) -> Msg:
    ns = int(round(seconds * 1e9))
    return _t("builtin_interfaces/msg/Duration")(sec=ns // 10**9, nanosec=ns % 10**9)


def header(stamp_ns: int, frame_id: str) -> Msg:
    return _t("std_msgs/msg/Header")(stamp=time_msg(stamp_ns), frame_id=frame_id)


def string(text: str) -> Msg:
    return _t("std_msgs/msg/String")(data=text)


def point(x: float, y: float, z: float = 0.0) -> Msg:
    return _t("geometry_msgs/msg/Point")(x=float(x), y=float(y), z=float(z))


def colour(r: float, g: float, b: float, a: float = 1.0) -> Msg:
    return _t("std_msgs/msg/ColorRGBA")(r=float(r), g=float(g), b=float(b), a=float(a))


def quaternion(rotation: np.ndarray) -> Msg:
    """A unit quaternion (x, y, z, w) of a 3x3 rotation matrix."""
    m = np.asarray(rotation, dtype=float)
    w = np.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2.0
    x = np.copysign(np.sqrt(max(0.0, 1.0 + m[0, 0] - m[1, 1] - m[2, 2])) / 2.0, m[2, 1] - m[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1.0 - m[0, 0] + m[1, 1] - m[2, 2])) / 2.0, m[0, 2] - m[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1.0 - m[0, 0] - m[1, 1] + m[2, 2])) / 2.0, m[1, 0] - m[0, 1])
    return _t("geometry_msgs/msg/Quaternion")(x=float(x), y=float(y), z=float(z), w=float(w))


def pose(position: Sequence[float], rotation: np.ndarray | None = None) -> Msg:
    q = quaternion(np.eye(3) if rotation is None else rotation)
    return _t("geometry_msgs/msg/Pose")(position=point(*position), orientation=q)


def marker(stamp_ns: int, frame_id: str, ns: str, marker_id: int, kind: str, *, position: Sequence[float] = (0, 0, 0),
           scale: Sequence[float] = (1, 1, 1), rgba: Sequence[float] = (1, 1, 1, 1),
           points: Sequence[Sequence[float]] = (), text: str = "", action: str = "ADD") -> Msg:
    """A visualization_msgs/Marker; ``kind`` names its type (SPHERE, ARROW, LINE_LIST, TEXT_VIEW_FACING ...)."""
    cls = _t("visualization_msgs/msg/Marker")
    return cls(header=header(stamp_ns, frame_id), ns=ns, id=int(marker_id), type=getattr(cls, kind),
               action=getattr(cls, action), pose=pose(position),
               scale=_t("geometry_msgs/msg/Vector3")(x=float(scale[0]), y=float(scale[1]), z=float(scale[2])),
               color=colour(*rgba), lifetime=duration_msg(0.0), frame_locked=False,
               points=[point(*p) for p in points], colors=[], texture_resource="",
               texture=_t("sensor_msgs/msg/CompressedImage")(header=header(0, ""), format="",
                                                             data=np.zeros(0, np.uint8)),
               uv_coordinates=[], text=text, mesh_resource="",
               mesh_file=_t("visualization_msgs/msg/MeshFile")(filename="", data=np.zeros(0, np.uint8)),
               mesh_use_embedded_materials=False)


def marker_array(markers: Sequence[Msg]) -> Msg:
    return _t("visualization_msgs/msg/MarkerArray")(markers=list(markers))


def image_marker(stamp_ns: int, frame_id: str, ns: str, marker_id: int, points_px: Sequence[Sequence[float]],
                 colours: Sequence[Sequence[float]], width_px: float = 2.0) -> Msg:
    """A visualization_msgs/ImageMarker LINE_LIST: pairs of pixel points, one colour per point."""
    cls = _t("visualization_msgs/msg/ImageMarker")
    # the generated class's constants (LINE_LIST, ADD) are not part of rosbags' MsgType
    line_list, add = cls.LINE_LIST, cls.ADD  # type: ignore[attr-defined]
    return cls(header=header(stamp_ns, frame_id), ns=ns, id=int(marker_id), type=line_list, action=add,
               position=point(0, 0), scale=float(width_px), outline_color=colour(1, 1, 1), filled=0,
               fill_color=colour(0, 0, 0, 0), lifetime=duration_msg(0.0), points=[point(u, v) for u, v in points_px],
               outline_colors=[colour(*c) for c in colours])


def joint_trajectory(stamp_ns: int, frame_id: str, names: Sequence[str], positions: Sequence[ArrayLike],
                     times_s: Sequence[float]) -> Msg:
    point_cls = _t("trajectory_msgs/msg/JointTrajectoryPoint")
    pts = [point_cls(positions=np.asarray(q, dtype=np.float64), velocities=np.zeros(0), accelerations=np.zeros(0),
                     effort=np.zeros(0), time_from_start=duration_msg(t))
           for q, t in zip(positions, times_s, strict=True)]
    return _t("trajectory_msgs/msg/JointTrajectory")(header=header(stamp_ns, frame_id), joint_names=list(names),
                                                     points=pts)


def joint_state(stamp_ns: int, names: Sequence[str], positions: ArrayLike) -> Msg:
    return _t("sensor_msgs/msg/JointState")(header=header(stamp_ns, ""), name=list(names),
                                            position=np.asarray(positions, dtype=np.float64),
                                            velocity=np.zeros(0), effort=np.zeros(0))


def image(stamp_ns: int, frame_id: str, fields: Mapping[str, int | str | NDArray[np.uint8]]) -> Msg:
    return _t("sensor_msgs/msg/Image")(header=header(stamp_ns, frame_id), **fields)


def compressed_image(stamp_ns: int, frame_id: str, fmt: str, data: bytes) -> Msg:
    return _t("sensor_msgs/msg/CompressedImage")(header=header(stamp_ns, frame_id), format=fmt,
                                                 data=np.frombuffer(data, dtype=np.uint8))


def camera_info(stamp_ns: int, frame_id: str, width: int, height: int, fx: float, fy: float, cx: float,
                cy: float) -> Msg:
    """A pinhole sensor_msgs/CameraInfo without distortion (``plumb_bob``, D = 0)."""
    roi = _t("sensor_msgs/msg/RegionOfInterest")(x_offset=0, y_offset=0, height=0, width=0, do_rectify=False)
    k = np.array([fx, 0, cx, 0, fy, cy, 0, 0, 1], dtype=np.float64)
    p = np.array([fx, 0, cx, 0, 0, fy, cy, 0, 0, 0, 1, 0], dtype=np.float64)
    return _t("sensor_msgs/msg/CameraInfo")(header=header(stamp_ns, frame_id), height=int(height), width=int(width),
                                            distortion_model="plumb_bob", d=np.zeros(5), k=k,
                                            r=np.eye(3).reshape(-1), p=p, binning_x=0, binning_y=0, roi=roi)


def transform(stamp_ns: int, parent: str, child: str, matrix: np.ndarray) -> Msg:
    """A geometry_msgs/TransformStamped of the 4x4 ``matrix`` (the child's pose in the parent)."""
    m = np.asarray(matrix, dtype=float)
    tr = _t("geometry_msgs/msg/Transform")(translation=_t("geometry_msgs/msg/Vector3")(
        x=float(m[0, 3]), y=float(m[1, 3]), z=float(m[2, 3])), rotation=quaternion(m[:3, :3]))
    return _t("geometry_msgs/msg/TransformStamped")(header=header(stamp_ns, parent), child_frame_id=child,
                                                    transform=tr)


def tf_message(transforms: Sequence[Msg]) -> Msg:
    return _t("tf2_msgs/msg/TFMessage")(transforms=list(transforms))
