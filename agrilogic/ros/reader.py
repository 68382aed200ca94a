"""Reading a recording: rosbag2 (MCAP or sqlite3 storage, a folder or a single file) or a ROS 1 bag,
through ``rosbags`` (the ``ros`` extra). Every failure of the library becomes one
:class:`~agrilogic.errors.InputError` naming the file or the topic.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from agrilogic.errors import InputError
from agrilogic.ros.topics import TopicInfo

if TYPE_CHECKING:
    from rosbags.highlevel import AnyReader
    from rosbags.interfaces import Connection


def _rosbags() -> type[AnyReader]:
    try:
        from rosbags.highlevel import AnyReader
    except ImportError:
        raise InputError("rosbags", "reading recordings needs the 'ros' extra: pip install 'agrilogic[ros]'") from None
    return AnyReader


@dataclass(frozen=True)
class Stamped:
    """One message's place in the recording: its header stamp and log time [ns], and its index."""

    stamp_ns: int
    log_ns: int
    index: int


class Recording:
    """An open recording; use :func:`open_recording`. Times in nanoseconds."""

    def __init__(self, reader: AnyReader, path: Path) -> None:
        self._reader = reader
        self.path = path

    @property
    def is_ros2(self) -> bool:
        return bool(self._reader.is2)

    @property
    def start_ns(self) -> int:
        return int(self._reader.start_time) if self._reader.message_count else 0

    @property
    def end_ns(self) -> int:
        # rosbags reports the end exclusive (the last message's time + 1 ns)
        return max(self.start_ns, int(self._reader.end_time) - 1) if self._reader.message_count else 0

    def topics(self) -> dict[str, TopicInfo]:
        """Every topic with its type and message count."""
        counts: dict[str, int] = {}
        types: dict[str, str] = {}
        for c in self._reader.connections:
            counts[c.topic] = counts.get(c.topic, 0) + int(c.msgcount)
            types.setdefault(c.topic, c.msgtype)
        return {t: TopicInfo(t, types[t], counts[t]) for t in sorted(counts)}

    def _connections(self, topics: Sequence[str]) -> list[Connection]:
        return [c for c in self._reader.connections if c.topic in topics]

    def messages(self, topics: Sequence[str]) -> Iterator[tuple[str, int, Any]]:
        """(topic, log time [ns], deserialised message) of ``topics``, in log-time order. A message is
        rosbags' object of its type, read by attribute (the readers' Protocols, agrilogic/ros/images.py)."""
        conns = self._connections(topics)
        if not conns:
            return
        try:
            for conn, log_ns, raw in self._reader.messages(connections=conns):
                yield conn.topic, int(log_ns), self._deserialize(raw, conn)
        except InputError:
            raise
        except Exception as exc:  # the storage libraries raise their own types for damaged files
            raise InputError(str(self.path), f"damaged recording ({type(exc).__name__}: {exc})") from None

    def raw_messages(self) -> Iterator[tuple[Connection, int, bytes]]:
        """(connection, log time [ns], raw bytes) of every message (``--copy-inputs``)."""
        try:
            yield from self._reader.messages()
        except Exception as exc:
            raise InputError(str(self.path), f"damaged recording ({type(exc).__name__}: {exc})") from None

    @property
    def connections(self) -> list[Connection]:
        return list(self._reader.connections)

    def deserialize_raw(self, raw: bytes, conn: Connection) -> object:
        return self._deserialize(raw, conn)

    def _deserialize(self, raw: bytes, conn: Connection) -> object:
        try:
            return self._reader.deserialize(raw, conn.msgtype)
        except Exception as exc:
            raise InputError(conn.topic, f"cannot decode a {conn.msgtype} message ({type(exc).__name__}: {exc})"
                             ) from None

    def stamps(self, topic: str) -> list[Stamped]:
        """Every message's header stamp on ``topic`` (log time where a message has no header)."""
        out = []
        for k, (_, log_ns, msg) in enumerate(self.messages([topic])):
            header = getattr(msg, "header", None)
            stamp = log_ns if header is None else int(header.stamp.sec) * 10**9 + int(header.stamp.nanosec)
            out.append(Stamped(stamp, log_ns, k))
        return out


@contextmanager
def open_recording(path: str | Path) -> Iterator[Recording]:
    """Open ``path`` (a rosbag2 folder, a ``.mcap`` / ``.db3`` file, or a ROS 1 ``.bag``).

    Raises:
        InputError: missing, not a recording, or damaged (one line naming the file).
    """
    any_reader = _rosbags()
    from rosbags.typesys import Stores, get_typestore

    p = Path(path)
    if not p.exists():
        raise InputError(str(p), "recording not found")
    target = p
    if p.is_dir() and p.suffix == ".bag":  # rosbags takes a *.bag path for ROS 1: open the folder's one storage file
        files = sorted(p.glob("*.mcap")) or sorted(p.glob("*.db3"))
        if len(files) == 1:
            target = files[0]
    try:
        reader = any_reader([target], default_typestore=get_typestore(Stores.ROS2_HUMBLE))
        reader.open()
    except Exception as exc:  # rosbags raises its own error types (and struct/yaml/sqlite ones) for damaged files
        raise InputError(str(p), f"not a readable ROS recording ({type(exc).__name__}: "
                         f"{' '.join(str(exc).split()) or 'damaged'})") from None
    try:
        yield Recording(reader, p)
    finally:
        with contextlib.suppress(Exception):  # closing a damaged file can fail again; the first error counts
            reader.close()
