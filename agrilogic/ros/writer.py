"""Writing a recording: rosbag2 with MCAP storage, through ``rosbags``, whole or not at all.

The recording is written into a hidden folder beside ``OUT`` and renamed to ``OUT`` when it is
complete (:func:`os.replace`, atomic on one file system), so a reader never sees half of one.
A long ``bag plan`` keeps what it has decided in ``OUT.partial/`` (:class:`PartStore`, one file
per frame through :func:`agrilogic.atomic.write_atomic`): run the same command again after an
interruption and the frames already there are not planned again; the folder goes away once
``OUT`` is written. The per-frame summary is ``OUT/frames.jsonl`` (one line per frame).
"""

from __future__ import annotations

import heapq
import json
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.ros import messages

if TYPE_CHECKING:
    from rosbags.interfaces import Connection
    from rosbags.typesys.store import Msg

SUMMARY = "frames.jsonl"
PART_FORMAT = "agrilogic.bag.part/1"


def check_new(out: Path) -> None:
    """Raise InputError when ``out`` exists (a recording is never written over)."""
    if out.exists():
        raise InputError(str(out), "exists already; remove it or choose another OUT (a recording is never overwritten)")


class PartStore:
    """``OUT.partial/``: the frames decided so far, one JSON file each, and the options they were decided with."""

    def __init__(self, out: Path, options: Mapping[str, object]) -> None:
        self.root = out.with_name(out.name + ".partial")
        self.options = dict(options)
        run = self.root / "run.json"
        if run.is_file():
            try:
                before = json.loads(run.read_text(encoding="utf-8"))
            except json.JSONDecodeError:
                before = None
            if before != self.options:
                raise InputError(str(self.root), "holds frames decided with other options or another recording; "
                                 "rerun with the same options, or remove it to start over")
        else:
            write_atomic(run, json.dumps(self.options, indent=1, sort_keys=True) + "\n")

    def _path(self, key: str) -> Path:
        return self.root / "frames" / f"{key}.json"

    def get(self, key: str) -> dict[str, Any] | None:
        """The part stored under ``key``, or None (a part that cannot be read counts as absent)."""
        p = self._path(key)
        if not p.is_file():
            return None
        try:
            part = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, json.JSONDecodeError):
            return None
        return part if isinstance(part, dict) and part.get("format") == PART_FORMAT else None

    def put(self, key: str, part: Mapping[str, object]) -> None:
        write_atomic(self._path(key), json.dumps({"format": PART_FORMAT, **part}) + "\n")

    def remove(self) -> None:
        shutil.rmtree(self.root, ignore_errors=True)


#: One message to write: (log time [ns], topic, message value).
Item = tuple[int, str, "Msg"]


def write_recording(out: Path, items: Iterable[Item], summary: Sequence[Mapping[str, object]] | None = None,
                    copy: Iterator[tuple[Connection, int, bytes]] | None = None,
                    skip_topics: Sequence[str] = ()) -> Path:
    """Write ``items`` (sorted here by log time) as the rosbag2 recording ``out`` (MCAP storage),
    with ``copy``'s raw messages (connection, log time, CDR bytes; in log-time order) merged in,
    minus ``skip_topics``, and ``summary`` as ``out/frames.jsonl``. Atomic: ``out`` appears complete.

    Raises:
        InputError: ``out`` exists, or its folder cannot be written.
    """
    from rosbags.rosbag2 import StoragePlugin, Writer

    check_new(out)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent))
    except OSError as exc:
        raise InputError(str(out), f"cannot write the recording ({exc.strerror})") from None
    try:
        inner = tmp / out.name  # rosbags names the .mcap after its folder: the name it will have
        store = messages.typestore()
        ours = sorted(((int(ns), topic, messages.serialize(msg), msg.__msgtype__) for ns, topic, msg in items),
                      key=lambda x: (x[0], x[1]))
        conns: dict[tuple[str, str], Connection] = {}
        with Writer(inner, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            def connection(topic: str, msgtype: str, source: Connection | None = None) -> Connection:
                if (topic, msgtype) not in conns:
                    if source is not None and source.msgdef is not None and source.digest:
                        conns[(topic, msgtype)] = writer.add_connection(
                            topic, msgtype, msgdef=source.msgdef.data, rihs01=source.digest)
                    else:
                        conns[(topic, msgtype)] = writer.add_connection(topic, msgtype, typestore=store)
                return conns[(topic, msgtype)]

            theirs = ((int(ns), c.topic, raw, c.msgtype, c) for c, ns, raw in (copy or iter(())) if
                      c.topic not in skip_topics)
            for ns, topic, raw, msgtype, *source in heapq.merge(
                    ((*x, None) for x in ours), theirs, key=lambda x: x[0]):
                writer.write(connection(topic, msgtype, source[0] if source else None), ns, raw)
        if summary is not None:
            write_atomic(inner / SUMMARY, "".join(json.dumps(s, sort_keys=False) + "\n" for s in summary))
        os.replace(inner, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out
