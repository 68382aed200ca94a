"""The campaign log written: durable appends, the repair of a torn or damaged last line (keeping a
complete one), links never followed, and a read-only or full disk as one line."""

from __future__ import annotations

import copy
import errno
import json
import os
import tempfile
from pathlib import Path
from typing import Any

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.records.log_writer import LOG_NAME, TrialLog, write_json

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "run" / "trials.jsonl"


def rec(tid: str, pair: str) -> dict[str, Any]:
    raw: dict[str, Any] = copy.deepcopy(json.loads(FIXTURE.read_text(encoding="utf-8").splitlines()[0]))
    raw["trial_id"] = tid
    raw["config"] = {**raw["config"], "pair": pair, "label": "rules"}
    return raw


def test_torn_last_line_is_repaired(tmp_path: Path) -> None:
    log = TrialLog(tmp_path / LOG_NAME)
    log.append(rec("a", "t0000"))
    log.append(rec("b", "t0001"))
    with open(log.path, "ab") as fh:
        fh.write(b'{"trial_id": "c", "conf')
    assert log.repair() == len(b'{"trial_id": "c", "conf')
    assert log.keys() == {("t0000", "rules"), ("t0001", "rules")}
    assert log.path.read_bytes().endswith(b"}\n") and log.repair() == 0
    with open(log.path, "ab") as fh:  # a damaged complete last line is dropped too
        fh.write(b"{not json}\n")
    log.repair()
    assert len(log.records()) == 2
    text = log.path.read_text()
    log.path.write_text("{broken\n" + text)  # damage in the middle is not silently dropped
    with pytest.raises(InputError, match=":1"):
        log.repair()


def test_a_complete_last_record_without_its_newline_is_kept(tmp_path: Path) -> None:
    log = TrialLog(tmp_path / LOG_NAME)
    log.append(rec("a", "t0000"))
    with open(log.path, "ab") as fh:  # e.g. written by hand, or by an editor that strips the last newline
        fh.write(json.dumps(rec("b", "t0001")).encode())
    assert log.repair() == 0
    assert [r["trial_id"] for r in log.records()] == ["a", "b"]
    assert log.path.read_bytes().endswith(b"}\n")
    log.append(rec("c", "t0002"))  # the next append starts a line of its own
    assert [r["trial_id"] for r in log.records()] == ["a", "b", "c"]


def test_a_log_that_is_a_link_is_refused_and_its_target_untouched(tmp_path: Path) -> None:
    target = tmp_path / "elsewhere.jsonl"
    target.write_bytes(b'{"precious": 1}\n{"torn')
    link = tmp_path / LOG_NAME
    link.symlink_to(target)
    log = TrialLog(link)
    with pytest.raises(InputError, match="symbolic link"):
        log.repair()
    with pytest.raises(InputError, match="cannot append"):
        log.append(rec("a", "t0000"))  # O_NOFOLLOW
    assert target.read_bytes() == b'{"precious": 1}\n{"torn'


def test_a_deep_last_line_is_no_recursion_error(tmp_path: Path) -> None:
    log = TrialLog(tmp_path / LOG_NAME)
    log.append(rec("a", "t0000"))
    with open(log.path, "ab") as fh:
        fh.write(b"[" * 100_000 + b"]" * 100_000 + b"\n")
    log.repair()  # kept: the strict reader names it with its line
    with pytest.raises(InputError, match=":2: not JSON \\(nested deeper"):
        log.records()


def read_only(path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Make ``path`` read-only: chmod where that binds, else (root) every create in it fails with EROFS."""
    path.chmod(0o555)
    if os.geteuid() != 0:
        return
    real_open, real_mkstemp = os.open, tempfile.mkstemp

    def refuse(*_: Any) -> Any:
        raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(path))

    monkeypatch.setattr(os, "open", lambda p, flags, *a: refuse() if flags & (os.O_WRONLY | os.O_RDWR)
                        and Path(p).parent == path else real_open(p, flags, *a))
    monkeypatch.setattr(tempfile, "mkstemp", lambda *a, **kw: refuse() if Path(kw.get("dir", "")) == path
                        else real_mkstemp(*a, **kw))


def test_a_read_only_run_directory_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    run = tmp_path / "run"
    run.mkdir()
    read_only(run, monkeypatch)
    try:
        with pytest.raises(InputError, match="cannot append to the campaign log"):
            TrialLog(run / LOG_NAME).append(rec("a", "t0000"))
        with pytest.raises(InputError, match="cannot write"):
            write_json(run / "campaign.json", {})
        with pytest.raises(InputError, match="cannot write the campaign log"):
            TrialLog(run / LOG_NAME).rewrite([rec("a", "t0000")])
    finally:
        run.chmod(0o755)


def test_a_full_disk_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    log = TrialLog(tmp_path / LOG_NAME)
    log.append(rec("a", "t0000"))

    def full(*_: Any) -> int:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "write", full)
    with pytest.raises(InputError, match="No space left on device"):
        log.append(rec("b", "t0001"))
    monkeypatch.setattr(os, "fsync", full)  # write_atomic writes through a file object, then fsyncs
    with pytest.raises(InputError, match="No space left on device"):
        log.rewrite([rec("a", "t0000")])
    monkeypatch.undo()
    assert [r["trial_id"] for r in log.records()] == ["a"]  # nothing lost
