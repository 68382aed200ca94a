"""Opening recordings: a folder, its .mcap file, a folder named *.bag; damaged and missing files
give one line naming the file."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.ros.reader import open_recording


def test_topics_counts_and_time_span(make_bag: Callable[..., Path]) -> None:
    bag = make_bag(frames=3, period_s=0.5)
    with open_recording(bag) as rec:
        topics = rec.topics()
        assert rec.is_ros2
        assert rec.end_ns - rec.start_ns == 1_000_000_000
        stamps = rec.stamps("/camera/color/image_raw")
    assert {n: (t.msgtype, t.count) for n, t in topics.items()} == {
        "/camera/color/image_raw": ("sensor_msgs/msg/Image", 3),
        "/camera/aligned_depth_to_color/image_raw": ("sensor_msgs/msg/Image", 3),
        "/camera/color/camera_info": ("sensor_msgs/msg/CameraInfo", 3)}
    assert [s.index for s in stamps] == [0, 1, 2]


def test_the_mcap_file_alone_and_a_folder_named_like_a_ros1_bag(make_bag: Callable[..., Path],
                                                                tmp_path: Path) -> None:
    bag = make_bag(frames=1)
    mcap = next(bag.glob("*.mcap"))
    with open_recording(mcap) as rec:
        assert len(rec.topics()) == 3
    renamed = tmp_path / "trial.bag"
    shutil.copytree(bag, renamed)
    with open_recording(renamed) as rec:
        assert len(rec.topics()) == 3


def test_a_damaged_recording_is_one_line(make_bag: Callable[..., Path], tmp_path: Path) -> None:
    bag = make_bag(frames=1)
    mcap = next(bag.glob("*.mcap"))
    broken = tmp_path / "broken.mcap"
    data = mcap.read_bytes()
    broken.write_bytes(data[: len(data) // 3])  # cut short: no summary, no footer
    with pytest.raises(InputError) as err, open_recording(broken) as rec:
        list(rec.messages(list(rec.topics())))
    assert err.value.one_line().startswith(str(broken))
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(b"not a recording at all")
    with pytest.raises(InputError, match="not a readable ROS recording"), open_recording(garbage):
        pass


def test_a_missing_recording(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="recording not found"), open_recording(tmp_path / "nope"):
        pass
