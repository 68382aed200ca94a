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
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path

from agrilogic import jsonio
from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.eval.records.lines import read_records
from agrilogic.eval.records.trial_json import TrialJson

LOG_NAME = "trials.jsonl"
#: Where a resume moves repeated records that differ from the kept one (nothing is deleted).
DUPLICATES_NAME = "trials.duplicates.jsonl"


def record_line(record: Mapping[str, object]) -> str:
    """One record as one compact JSON line (no NaN: the schema has none)."""
    return json.dumps(record, separators=(",", ":"), ensure_ascii=False, allow_nan=False) + "\n"


def record_key(record: TrialJson) -> tuple[str, str]:
    """(pair id, planner label): what identifies a trial's record for a resume."""
    cfg = record.get("config", {})
    return str(cfg.get("pair", record.get("trial_id"))), str(cfg.get("label", cfg.get("planner")))


class TrialLog:
    """``trials.jsonl``: one JSON record per line, appended durably.

    Every file operation that fails (a read-only run directory, a full disk) is one
    :class:`~agrilogic.errors.InputError` naming the file; a log that is a symbolic link is
    refused rather than followed (a repair would truncate the link's target).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def refuse_link(self) -> None:
        """Raises InputError when the log is a symbolic link (never followed)."""
        if self.path.is_symlink():
            raise InputError(str(self.path), "is a symbolic link; a campaign log is never written through a "
                             "link (replace it with the file itself, or use another --out)")

    def repair(self) -> int:
        """Cut a torn last line (a record whose write was interrupted); returns bytes dropped.

        A last line that lacks only its newline but is complete JSON is kept (the newline is
        added); a damaged last complete line is dropped too.

        Raises:
            InputError: the log is a symbolic link, cannot be read or written, or a complete line
                in the middle of the log is not JSON.
        """
        self.refuse_link()
        if not self.path.exists():
            return 0
        with disk_errors(self.path, "repair the campaign log"):
            data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1
        keep = len(data)
        tail = data[end:]
        if tail:
            if tail.strip() and _is_json(tail):  # complete; only the newline was not written
                with disk_errors(self.path, "repair the campaign log"):
                    self._write(b"\n")
                data += b"\n"
                keep = len(data)
            else:  # the write was cut short
                keep = end
        lines = data[:keep].split(b"\n")
        for n, line in enumerate(lines[:-1], start=1):
            if not line.strip() or _is_json(line):
                continue
            if n == len(lines) - 1:  # the last complete line itself is damaged: drop it too
                keep = sum(len(x) + 1 for x in lines[:n - 1])
            else:
                raise InputError(f"{self.path}:{n}", "not a JSON record (the log is damaged; "
                                 "move it away to start over)")
        if keep < len(data):
            with disk_errors(self.path, "repair the campaign log"), open(self.path, "r+b") as fh:
                fh.truncate(keep)
                fh.flush()
                os.fsync(fh.fileno())
        return len(data) - keep

    def records(self) -> list[TrialJson]:
        """Every record, each read by :func:`agrilogic.eval.records.lines.parse_record` (the
        report's strict reader).

        Raises:
            InputError: ``file:line: problem`` for a line that is not a trial record.
        """
        if not self.path.exists():
            return []
        return [r for _, r in read_records(self.path)]

    def keys(self) -> set[tuple[str, str]]:
        return {record_key(r) for r in self.records()}

    def append(self, record: Mapping[str, object]) -> None:
        """Append one record as one line: a single write, then flush and fsync."""
        with disk_errors(self.path, "append to the campaign log"):
            self._write(record_line(record).encode())

    def _write(self, data: bytes) -> None:
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT | os.O_NOFOLLOW, 0o644)
        try:
            view = memoryview(data)
            while view:
                n = os.write(fd, view)
                view = view[n:]
            os.fsync(fd)
        finally:
            os.close(fd)

    def rewrite(self, records: Iterable[Mapping[str, object]], path: Path | None = None) -> None:
        """Replace the log (or write ``path``) atomically (:func:`agrilogic.atomic.write_atomic`:
        temporary file, fsync, rename); the lines are serialised into one string first."""
        target = path or self.path
        text = "".join(record_line(r) for r in records)
        with disk_errors(target, "write the campaign log"):
            write_atomic(target, text)


def _is_json(line: bytes) -> bool:
    """Whether a line is one JSON value (bounded: never recurses past the depth bound)."""
    try:
        text = line.decode("utf-8")
        if jsonio.text_depth(text) > jsonio.MAX_DEPTH:
            return True  # complete JSON or not, the strict reader names the problem with its line
        json.loads(text)
    except (ValueError, RecursionError):  # JSONDecodeError and UnicodeDecodeError are ValueErrors
        return False
    return True


@contextmanager
def disk_errors(path: Path, what: str) -> Iterator[None]:
    """An ``OSError`` (read-only folder, full disk, a link where a file belongs) as one
    InputError: ``PATH: cannot WHAT (REASON)``."""
    try:
        yield
    except OSError as exc:
        raise InputError(str(exc.filename or path), f"cannot {what} ({exc.strerror or exc})") from None


def write_json(path: Path, obj: object) -> None:
    """``obj`` as indented JSON, written atomically (``campaign.json``, ``sweep.json``, ``replay.json``).

    Raises:
        InputError: the file cannot be written (a read-only folder, a full disk).
    """
    text = json.dumps(obj, indent=2) + "\n"
    with disk_errors(path, "write"):
        write_atomic(path, text)
