"""From a recording to :class:`~agrilogic.ros.pipeline.Frame` values: the stamp scan (encodings and
sizes checked up front, so bad input stops before any planning) and one streaming pass that
decodes exactly the messages the selected frames need.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

import numpy as np

from agrilogic.errors import InputError
from agrilogic.ros.images import check_encoding, colour_array, depth_array_m, image_size, resample_depth
from agrilogic.ros.matching import FrameRef, match, select
from agrilogic.ros.pipeline import CameraModel, Frame
from agrilogic.ros.reader import Recording, Stamped
from agrilogic.ros.topics import BASE_FRAME, TF_STATIC

ROLES = ("rgb", "depth", "info", "depth_info")


@dataclass(frozen=True)
class Scan:
    """The selected frames with their partners, and the topics they come from."""

    topics: Mapping[str, str | None]
    refs: tuple[FrameRef, ...]
    total_frames: int


def _stamps(rec: Recording, topic: str, role: str) -> tuple[list[Stamped], tuple[int, int] | None]:
    """Every message's stamp on ``topic``, checking each image's encoding; the raw image size (if one)."""
    out: list[Stamped] = []
    size: tuple[int, int] | None = None
    for k, (_, log_ns, msg) in enumerate(rec.messages([topic])):
        if role in ("rgb", "depth"):
            check_encoding(msg, topic, depth=role == "depth")
            size = size or image_size(msg)
        stamp = msg.header.stamp
        out.append(Stamped(int(stamp.sec) * 10**9 + int(stamp.nanosec), log_ns, k))
    return out, size


def scan(rec: Recording, topics: Mapping[str, str | None], at_s: Sequence[float], every: int | None,
         tolerance_s: float) -> Scan:
    """Select the frames and match their partners (agrilogic/ros/matching.py).

    Raises:
        InputError: an unknown encoding, a topic without messages, a frame with no partner in
            ``tolerance_s``, or raw colour and depth images of different sizes without
            ``--depth-camera-info`` (one line, naming the topic).
    """
    stamps: dict[str, list[Stamped]] = {}
    sizes: dict[str, tuple[int, int] | None] = {}
    for role in ROLES:
        topic = topics.get(role)
        if topic:
            stamps[role], sizes[role] = _stamps(rec, topic, role)
    if not stamps["rgb"]:
        raise InputError(str(topics["rgb"]), "has no messages")
    start = rec.start_ns
    chosen = select(stamps["rgb"], min(start, stamps["rgb"][0].stamp_ns), at_s, every)
    refs = match(chosen, stamps["depth"], stamps["info"], dict(topics), tolerance_s, start,
                 stamps.get("depth_info", []))
    rgb_size, depth_size = sizes.get("rgb"), sizes.get("depth")
    if rgb_size and depth_size and rgb_size != depth_size and not topics.get("depth_info"):
        raise mismatch(str(topics["depth"]), depth_size, rgb_size)
    return Scan(topics, tuple(refs), len(stamps["rgb"]))


def mismatch(topic: str, depth: tuple[int, int], colour: tuple[int, int]) -> InputError:
    return InputError(topic, f"the depth image is {depth[0]}x{depth[1]}, the colour image {colour[0]}x{colour[1]}: "
                      "record the depth aligned to colour, or give --depth-camera-info TOPIC (the depth "
                      "image's own intrinsics, sharing the colour camera's optical centre)")


class _Header(Protocol):
    frame_id: str


class CameraInfoMessage(Protocol):
    """A ``sensor_msgs/CameraInfo`` as a deserialiser builds it (read by attribute)."""

    header: _Header
    width: int
    height: int
    k: Sequence[float] | np.ndarray


def camera_model(msg: CameraInfoMessage, topic: str, size: tuple[int, int]) -> CameraModel:
    """The pinhole model of a CameraInfo; its size must be the colour image's (0 x 0 = unset)."""
    k = [float(x) for x in msg.k]
    w, h = int(msg.width), int(msg.height)
    if len(k) != 9 or k[0] <= 0 or k[4] <= 0:
        raise InputError(topic, f"camera info has no usable K (fx, fy > 0), got {k}")
    if (w, h) != (0, 0) and (w, h) != size:
        raise InputError(topic, f"camera info is for {w}x{h} images, the colour image is {size[0]}x{size[1]}")
    return CameraModel(size[0], size[1], k[0], k[4], k[2], k[5], str(msg.header.frame_id) or "camera_optical_frame")


def static_transforms(rec: Recording) -> dict[str, tuple[str, np.ndarray]]:
    """child frame -> (parent frame, 4x4 pose of the child in the parent) of every /tf_static transform."""
    if TF_STATIC not in rec.topics():
        return {}
    out: dict[str, tuple[str, np.ndarray]] = {}
    for _, _, msg in rec.messages([TF_STATIC]):
        for tf in msg.transforms:
            q, p = tf.transform.rotation, tf.transform.translation
            x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
            m = np.eye(4)
            m[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                         [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                         [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
            m[:3, 3] = [float(p.x), float(p.y), float(p.z)]
            out[str(tf.child_frame_id)] = (str(tf.header.frame_id), m)
    return out


def base_pose(transforms: Mapping[str, tuple[str, np.ndarray]], frame: str, base: str = BASE_FRAME
              ) -> tuple[tuple[float, ...], ...] | None:
    """``frame``'s pose in ``base`` by chaining static transforms; None when no chain leads there."""
    pose, seen = np.eye(4), {frame}
    while frame != base:
        if frame not in transforms:
            return None
        frame, step = transforms[frame]
        pose = step @ pose
        if frame in seen:
            return None
        seen.add(frame)
    return tuple(tuple(round(float(v), 9) for v in row) for row in pose)


def _frame(refs: FrameRef, got: Mapping[str, Any], topics: Mapping[str, str | None], scene_id: str,
           transforms: Mapping[str, tuple[str, np.ndarray]]) -> Frame:
    rgb = colour_array(got["rgb"], str(topics["rgb"]))
    size = (rgb.shape[1], rgb.shape[0])
    camera = camera_model(got["info"], str(topics["info"]), size)
    camera = replace(camera, T_base_camera=base_pose(transforms, camera.frame_id))
    depth = depth_array_m(got["depth"], str(topics["depth"]))
    if depth.shape != rgb.shape[:2]:
        if "depth_info" not in got:
            raise mismatch(str(topics["depth"]), (depth.shape[1], depth.shape[0]), size)
        d = got["depth_info"].k
        depth = resample_depth(depth, (float(d[0]), float(d[4]), float(d[2]), float(d[5])), camera.k, size)
    return Frame(refs.rgb.stamp_ns, rgb, np.asarray(depth, dtype=np.float32), camera, scene_id)


def frame_key(ref: FrameRef) -> str:
    """The part name of a frame in OUT.partial: its colour stamp and message number."""
    return f"{ref.rgb.stamp_ns:020d}-{ref.rgb.index:06d}"


def load_frames(rec: Recording, sc: Scan, refs: Sequence[FrameRef]) -> Iterator[tuple[FrameRef, Frame]]:
    """Decode ``refs`` (a subset of ``sc.refs``) in one pass over their topics, in order."""
    want: dict[tuple[str, int], int] = {}  # (role, index) -> frames still needing it
    for ref in refs:
        for role in ROLES:
            s = getattr(ref, role)
            if s is not None:
                want[(role, s.index)] = want.get((role, s.index), 0) + 1
    roles_of: dict[str, list[str]] = {}
    for role in ROLES:
        if sc.topics.get(role):
            roles_of.setdefault(str(sc.topics[role]), []).append(role)
    transforms = static_transforms(rec)
    counters = dict.fromkeys(roles_of, 0)
    held: dict[tuple[str, int], Any] = {}
    pending = list(refs)
    for topic, _, msg in rec.messages(list(roles_of)):
        k = counters[topic]
        counters[topic] += 1
        for role in roles_of[topic]:
            if (role, k) in want:
                held[(role, k)] = msg
        while pending and all(getattr(pending[0], r) is None or (r, getattr(pending[0], r).index) in held
                              for r in ROLES):
            ref = pending.pop(0)
            got = {r: held[(r, getattr(ref, r).index)] for r in ROLES if getattr(ref, r) is not None}
            yield ref, _frame(ref, got, sc.topics, f"frame-{ref.rgb.index:06d}", transforms)
            for r in got:
                key = (r, getattr(ref, r).index)
                want[key] -= 1
                if not want[key]:
                    del held[key]
        if not pending:
            return
