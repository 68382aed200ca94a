"""Picking the colour, depth and camera-info topics: by type, the usual names, a word; overrides."""

from __future__ import annotations

import pytest

from agrilogic.errors import InputError
from agrilogic.ros.topics import CAMERA_INFO, COMPRESSED, IMAGE, STRING, TopicInfo, select_inputs, trajectory_topic


def _topics(*pairs: tuple[str, str]) -> dict[str, TopicInfo]:
    return {n: TopicInfo(n, t, 3) for n, t in pairs}


def test_the_usual_realsense_names_win_over_other_image_topics() -> None:
    topics = _topics(("/camera/color/image_raw", IMAGE), ("/camera/depth/image_rect_raw", IMAGE),
                     ("/camera/aligned_depth_to_color/image_raw", IMAGE), ("/camera/color/camera_info", CAMERA_INFO),
                     ("/camera/depth/camera_info", CAMERA_INFO), ("/sim/overview", IMAGE))
    got = select_inputs(topics)
    assert got == {"rgb": "/camera/color/image_raw", "depth": "/camera/aligned_depth_to_color/image_raw",
                   "info": "/camera/color/camera_info", "depth_info": None}


def test_unusual_names_are_found_by_a_word_and_by_type() -> None:
    topics = _topics(("/front/color_jpeg", COMPRESSED), ("/front/depth16", IMAGE), ("/front/info", CAMERA_INFO),
                     ("/log", STRING))
    got = select_inputs(topics)
    assert (got["rgb"], got["depth"], got["info"]) == ("/front/color_jpeg", "/front/depth16", "/front/info")


def test_given_topics_override_and_are_checked() -> None:
    topics = _topics(("/a", IMAGE), ("/b", IMAGE), ("/c", CAMERA_INFO), ("/log", STRING))
    got = select_inputs(topics, rgb="/b", depth="/a", info="/c")
    assert (got["rgb"], got["depth"], got["info"]) == ("/b", "/a", "/c")
    with pytest.raises(InputError, match="/nope: --rgb: no such topic"):
        select_inputs(topics, rgb="/nope")
    with pytest.raises(InputError, match="/log: --depth: a std_msgs/msg/String topic"):
        select_inputs(topics, depth="/log")


def test_a_missing_role_names_what_is_missing_and_the_option() -> None:
    topics = _topics(("/camera/color/image_raw", IMAGE), ("/camera/aligned_depth_to_color/image_raw", IMAGE))
    with pytest.raises(InputError) as err:
        select_inputs(topics)
    line = err.value.one_line()
    assert "no camera info topic (sensor_msgs/msg/CameraInfo)" in line and "--camera-info TOPIC" in line
    assert select_inputs(topics, need=False)["info"] is None


def test_trajectory_topics_per_arm() -> None:
    assert trajectory_topic("right") == "/agrilogic/trajectory/right"
