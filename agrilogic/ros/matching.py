"""Which colour frames ``bag plan`` reads, and the depth image and camera info that go with each.

Partners are matched by header stamp: the nearest message of the partner topic, within
``tolerance_s`` (default :data:`DEFAULT_TOLERANCE_S`). A camera-info topic with a single message
(a latched, transient-local publisher) goes with every frame. Pure functions over stamps.
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from dataclasses import dataclass

from agrilogic.errors import InputError
from agrilogic.ros.reader import Stamped

#: Half a frame at 30 Hz: a RealSense's aligned depth carries its colour frame's stamp exactly.
DEFAULT_TOLERANCE_S = 0.017


@dataclass(frozen=True)
class FrameRef:
    """One selected frame: its number among the colour messages and its three messages' places."""

    number: int
    rgb: Stamped
    depth: Stamped
    info: Stamped
    depth_info: Stamped | None = None


def select(rgb: Sequence[Stamped], start_ns: int, at_s: Sequence[float] = (), every: int | None = None
           ) -> list[Stamped]:
    """The colour frames to plan on: the one nearest each ``at_s`` [s from the recording's start],
    every ``every``-th one (0, N, 2N, ...), or all of them.

    Raises:
        InputError: ``every`` < 1, an ``at_s`` outside the recording, or both given.
    """
    if at_s and every is not None:
        raise InputError("--at/--every", "give one of them, not both")
    if every is not None:
        if every < 1:
            raise InputError("--every", f"must be >= 1, got {every}")
        return list(rgb[::every])
    if not at_s:
        return list(rgb)
    if not rgb:
        return []
    chosen: dict[int, Stamped] = {}
    last_s = (rgb[-1].stamp_ns - start_ns) / 1e9
    for t in at_s:
        if t < 0 or t > last_s + 1.0:
            raise InputError("--at", f"{t:g} s is outside the recording's colour frames (0 to {last_s:.3f} s)")
        want = start_ns + round(t * 1e9)
        best = min(rgb, key=lambda s: (abs(s.stamp_ns - want), s.index))
        chosen[best.index] = best
    return [chosen[k] for k in sorted(chosen)]


def nearest(stamps: Sequence[Stamped], stamp_ns: int) -> Stamped | None:
    """The message of ``stamps`` (sorted by stamp) whose stamp is nearest ``stamp_ns``."""
    if not stamps:
        return None
    keys = [s.stamp_ns for s in stamps]
    k = bisect.bisect_left(keys, stamp_ns)
    near = [stamps[j] for j in (k - 1, k) if 0 <= j < len(stamps)]
    return min(near, key=lambda s: abs(s.stamp_ns - stamp_ns))


def partner(stamps: Sequence[Stamped], frame: Stamped, topic: str, tolerance_s: float, start_ns: int,
            static_ok: bool = False) -> Stamped:
    """The partner of ``frame`` on ``topic``.

    Raises:
        InputError: the topic has no messages, or none within ``tolerance_s`` (one line, naming it).
    """
    if not stamps:
        raise InputError(topic, "has no messages")
    if static_ok and len(stamps) == 1:
        return stamps[0]
    best = nearest(stamps, frame.stamp_ns)
    assert best is not None
    gap_s = abs(best.stamp_ns - frame.stamp_ns) / 1e9
    if gap_s > tolerance_s:
        raise InputError(topic, f"no message within {tolerance_s:g} s of the colour frame stamped "
                         f"{(frame.stamp_ns - start_ns) / 1e9:.3f} s into the recording (nearest {gap_s:.3f} s "
                         "away; raise --tolerance or record the topics together)")
    return best


def match(frames: Sequence[Stamped], depth: Sequence[Stamped], info: Sequence[Stamped], topics: dict[str, str | None],
          tolerance_s: float, start_ns: int, depth_info: Sequence[Stamped] = ()) -> list[FrameRef]:
    """Every selected colour frame with its depth image and camera info (and the depth's own camera info)."""
    if tolerance_s < 0:
        raise InputError("--tolerance", f"must be >= 0 s, got {tolerance_s:g}")
    depth_s = sorted(depth, key=lambda s: s.stamp_ns)
    info_s = sorted(info, key=lambda s: s.stamp_ns)
    dinfo_s = sorted(depth_info, key=lambda s: s.stamp_ns)
    out = []
    for number, f in enumerate(frames):
        d = partner(depth_s, f, str(topics["depth"]), tolerance_s, start_ns)
        i = partner(info_s, f, str(topics["info"]), tolerance_s, start_ns, static_ok=True)
        di = (partner(dinfo_s, d, str(topics["depth_info"]), tolerance_s, start_ns, static_ok=True)
              if topics.get("depth_info") else None)
        out.append(FrameRef(number, f, d, i, di))
    return out
