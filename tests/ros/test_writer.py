"""The recording writer: complete or absent (never half a recording), never over an existing one;
the parts store of a resumable run. Read back with mcap-ros2-support, not the library that wrote."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

from agrilogic.errors import InputError
from agrilogic.ros import messages as m
from agrilogic.ros.writer import PartStore, write_recording

T0 = 1_767_225_600 * 10**9


def test_a_recording_with_its_summary_reads_back_independently(tmp_path: Path,
                                                               read_back: Callable[[Path], Any]) -> None:
    out = tmp_path / "rec"
    items = [(T0 + 2, "/b", m.string("two")), (T0 + 1, "/a", m.string("one")), (T0 + 3, "/a", m.string("three"))]
    write_recording(out, items, summary=[{"frame": 0}, {"frame": 1}])
    assert sorted(p.name for p in out.iterdir()) == ["frames.jsonl", "metadata.yaml", "rec.mcap"]
    assert (out / "frames.jsonl").read_text().splitlines() == ['{"frame": 0}', '{"frame": 1}']
    got = read_back(out)
    assert [(topic, ns, msg.data) for topic, ns, msg in got] == [("/a", T0 + 1, "one"), ("/b", T0 + 2, "two"),
                                                                ("/a", T0 + 3, "three")]
    assert not [p for p in tmp_path.iterdir() if p.name != "rec"]  # no temporary folder left


def test_an_existing_recording_is_never_overwritten(tmp_path: Path) -> None:
    out = tmp_path / "rec"
    out.mkdir()
    (out / "keep").write_text("mine")
    with pytest.raises(InputError, match="exists already"):
        write_recording(out, [(T0, "/a", m.string("x"))])
    assert (out / "keep").read_text() == "mine"


def test_a_failure_while_writing_leaves_nothing_behind(tmp_path: Path) -> None:
    out = tmp_path / "rec"

    def broken() -> Iterator[tuple[Any, int, bytes]]:
        raise OSError("disk gone")
        yield  # a generator

    with pytest.raises(OSError, match="disk gone"):
        write_recording(out, [(T0, "/a", m.string("x"))], copy=broken())
    assert list(tmp_path.iterdir()) == []


def test_parts_survive_and_must_match_the_options(tmp_path: Path) -> None:
    out = tmp_path / "rec"
    store = PartStore(out, {"planner": "rules"})
    assert store.get("f1") is None
    store.put("f1", {"summary": {"frame": 0}})
    again = PartStore(out, {"planner": "rules"})
    assert again.get("f1") == {"format": "agrilogic.bag.part/1", "summary": {"frame": 0}}
    (again.root / "frames" / "f2.json").write_text("{half")  # a torn part is simply not there
    assert again.get("f2") is None
    with pytest.raises(InputError, match="other options"):
        PartStore(out, {"planner": "asp"})
    again.remove()
    assert not again.root.exists()
