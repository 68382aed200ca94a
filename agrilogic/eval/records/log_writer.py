"""``trials.jsonl`` written: durable appends, torn-tail repair, atomic rewrites, resume keys.

Each record is appended as one line with a single ``write`` followed by fsync, so a killed
campaign leaves at most one torn last line; :meth:`TrialLog.repair` cuts it off on the next start,
and :func:`record_key` (pair id, planner label) is what a resume skips. A rewrite (the final sort,
a resolved duplicate, a per-planner view) goes through :func:`agrilogic.atomic.write_atomic`.
The campaign and the replays write through here; :mod:`agrilogic.eval.records.log` reads back.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError

LOG_NAME = "trials.jsonl"
#: Where a resume moves repeated records that differ from the kept one (nothing is deleted).
DUPLICATES_NAME = "trials.duplicates.jsonl"


def record_line(record: Mapping[str, Any]) -> str:
    """One record as one compact JSON line (no NaN: the schema has none)."""
    return json.dumps(record, separators=(",", ":"), ensure_ascii=False, allow_nan=False) + "\n"


def record_key(record: Mapping[str, Any]) -> tuple[str, str]:
    """(pair id, planner label): what identifies a trial's record for a resume."""
    cfg = record.get("config", {})
    return str(cfg.get("pair", record.get("trial_id"))), str(cfg.get("label", cfg.get("planner")))


class TrialLog:
    """``trials.jsonl``: one JSON record per line, appended durably."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def repair(self) -> int:
        """Cut a torn last line (a record whose write was interrupted); returns bytes dropped.

        Raises:
            InputError: a complete line in the middle of the log is not a JSON record.
        """
        if not self.path.exists():
            return 0
        data = self.path.read_bytes()
        keep = len(data)
        end = data.rfind(b"\n") + 1
        if end < len(data):  # no newline after the last bytes: the write was cut short
            keep = end
        lines = data[:keep].split(b"\n")
        for n, line in enumerate(lines[:-1], start=1):
            if not line.strip():
                continue
            try:
                json.loads(line)
            except (json.JSONDecodeError, UnicodeDecodeError):
                if n == len(lines) - 1:  # the last complete line itself is damaged: drop it too
                    keep = sum(len(x) + 1 for x in lines[:n - 1])
                else:
                    raise InputError(f"{self.path}:{n}", "not a JSON record (the log is damaged; "
                                     "move it away to start over)") from None
        if keep < len(data):
            with open(self.path, "r+b") as fh:
                fh.truncate(keep)
                fh.flush()
                os.fsync(fh.fileno())
        return len(data) - keep

    def records(self) -> list[dict[str, Any]]:
        if not self.path.exists():
            return []
        out = []
        for line in self.path.read_text(encoding="utf-8").splitlines():
            if line.strip():
                out.append(json.loads(line))
        return out

    def keys(self) -> set[tuple[str, str]]:
        return {record_key(r) for r in self.records()}

    def append(self, record: Mapping[str, Any]) -> None:
        """Append one record as one line: a single write, then flush and fsync."""
        data = record_line(record).encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            view = memoryview(data)
            while view:
                n = os.write(fd, view)
                view = view[n:]
            os.fsync(fd)
        finally:
            os.close(fd)

    def rewrite(self, records: Iterable[Mapping[str, Any]], path: Path | None = None) -> None:
        """Replace the log (or write ``path``) atomically (:func:`agrilogic.atomic.write_atomic`:
        temporary file, fsync, rename); the lines are serialised into one string first."""
        write_atomic(path or self.path, "".join(record_line(r) for r in records))


def write_json(path: Path, obj: Any) -> None:
    """``obj`` as indented JSON, written atomically (``campaign.json``, ``sweep.json``, ``replay.json``)."""
    write_atomic(path, json.dumps(obj, indent=2) + "\n")
