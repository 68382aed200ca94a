"""agrilogic.atomic.write_atomic: whole file or old file, never a half-written one or a leftover."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from agrilogic.atomic import FILE_MODE, write_atomic


def test_writes_bytes_and_text_and_creates_the_folder(tmp_path: Path) -> None:
    out = write_atomic(tmp_path / "a" / "b.bin", b"\x00\x01")
    assert out.read_bytes() == b"\x00\x01"
    write_atomic(tmp_path / "t.txt", "grüne Tomate\n")
    assert (tmp_path / "t.txt").read_text(encoding="utf-8") == "grüne Tomate\n"
    assert (out.stat().st_mode & 0o777) == FILE_MODE


def test_a_failed_write_keeps_the_old_content_and_leaves_no_temporary(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "log.jsonl"
    write_atomic(path, "old\n")

    def boom(src: object, dst: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        write_atomic(path, "new\n")
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["log.jsonl"]
