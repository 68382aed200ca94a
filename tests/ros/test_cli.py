"""``agrilogic bag``: registered, documented, and every bad input is one line and exit 2 with no OUT
left behind (these all stop before the model loads)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import pytest

from agrilogic.cli import main


def test_help_of_bag_and_its_commands(capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["bag", "--help"], ["bag", "info", "--help"], ["bag", "plan", "--help"]):
        assert main(argv) == 0
    out = capsys.readouterr().out
    for option in ("--rgb", "--depth", "--camera-info", "--at", "--every", "--tolerance", "--copy-inputs",
                   "--planner", "--feasibility", "--robot", "--checkpoint", "--alternatives", "-c NAME=VALUE",
                   "--threads", "the model's operating point"):
        assert option in out, option


def test_bag_info_lists_topics_and_the_inputs_it_would_use(make_bag: Callable[..., Path],
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    bag = make_bag(frames=3, colour="jpeg")
    assert main(["bag", "info", str(bag)]) == 0
    out = capsys.readouterr().out
    assert "9 messages, 0.200 s" in out
    assert any(line.split() == ["/camera/color/image_raw/compressed", "3", "sensor_msgs/msg/CompressedImage"]
               for line in out.splitlines())
    assert "colour image: /camera/color/image_raw/compressed" in out
    assert main(["bag", "info", str(bag), "--json", "--depth", "/camera/color/camera_info"]) == 2
    assert capsys.readouterr().err.startswith("agrilogic: error: /camera/color/camera_info: --depth: a ")
    assert main(["bag", "info", str(bag), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["inputs"] == {"rgb": "/camera/color/image_raw/compressed",
                              "depth": "/camera/aligned_depth_to_color/image_raw",
                              "camera_info": "/camera/color/camera_info"}


@pytest.mark.parametrize(("kw", "argv", "starts"), [
    ({"info": False}, [], "recording: no camera info topic"),
    ({"depth_size": (160, 90)}, [], "/camera/aligned_depth_to_color/image_raw: the depth image is 160x90"),
    ({"depth_offset_s": 0.05}, [], "/camera/aligned_depth_to_color/image_raw: no message within 0.017 s"),
    ({"colour": "yuv422"}, [], "/camera/color/image_raw: unknown colour encoding"),
    ({}, ["--at", "99"], "--at: 99 s is outside"),
    ({}, ["--depth", "/nope"], "/nope: --depth: no such topic"),
    ({}, ["--threads", "0"], "--threads: must be >= 1, got 0"),
])
def test_bad_input_is_one_line_exit_2_and_no_output(make_bag: Callable[..., Path], tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str], kw: dict[str, object],
                                                    argv: list[str], starts: str) -> None:
    bag = make_bag(**kw)
    out = tmp_path / "out"
    assert main(["bag", "plan", str(bag), "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"agrilogic: error: {starts}") and err.count("\n") == 1, err
    assert not out.exists()


def test_a_damaged_or_missing_recording_and_an_existing_out(tmp_path: Path, make_bag: Callable[..., Path],
                                                           capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"\0" * 40)
    for argv in (["bag", "info", str(bad)], ["bag", "plan", str(bad), "--out", str(tmp_path / "o")],
                 ["bag", "info", str(tmp_path / "missing")]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert err.startswith("agrilogic: error: ") and err.count("\n") == 1, err
    existing = tmp_path / "existing"
    existing.mkdir()
    assert main(["bag", "plan", str(make_bag()), "--out", str(existing)]) == 2
    assert "exists already" in capsys.readouterr().err
