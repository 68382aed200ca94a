"""From recordings to frames: every supported encoding decodes, and each defect stops the scan
with one line naming the topic (compressed colour, 16UC1 / 32FC1 / PNG depth, a depth image of
another size, a missing camera info, no partner within the tolerance, an unknown encoding)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from agrilogic.errors import InputError
from agrilogic.ros.frames import load_frames, scan
from agrilogic.ros.reader import open_recording
from agrilogic.ros.topics import select_inputs

DEPTH = "/camera/aligned_depth_to_color/image_raw"


def _frames(bag: Path, tolerance_s: float = 0.017, **topics: Any) -> list[Any]:
    with open_recording(bag) as rec:
        sc = scan(rec, select_inputs(rec.topics(), **topics), (), None, tolerance_s)
        return [f for _, f in load_frames(rec, sc, sc.refs)]


def _depth(w: int = 320, h: int = 180) -> np.ndarray:
    return (0.4 + 0.001 * np.arange(w * h, dtype=np.float32).reshape(h, w) % 1.0).astype(np.float32)


@pytest.mark.parametrize("colour", ["rgb8", "bgr8", "png"])
def test_lossless_colour_encodings_decode_exactly(make_bag: Callable[..., Path], colour: str,
                                                 rgb_ref: np.ndarray) -> None:
    frames = _frames(make_bag(colour=colour))
    assert len(frames) == 2
    assert np.array_equal(frames[0].rgb, rgb_ref)
    assert frames[0].camera.frame_id == "camera_color_optical_frame" and frames[0].camera.fx == 160.0


def test_a_compressed_jpeg_colour_image_decodes(make_bag: Callable[..., Path], rgb_ref: np.ndarray) -> None:
    frames = _frames(make_bag(colour="jpeg"))
    assert frames[0].rgb.shape == (180, 320, 3)
    assert np.abs(frames[0].rgb.astype(int) - rgb_ref.astype(int)).mean() < 3.0  # JPEG is lossy


@pytest.mark.parametrize("depth", ["16UC1", "png16", "compressedDepth"])
def test_millimetre_depth_decodes_to_metres(make_bag: Callable[..., Path], depth: str) -> None:
    want = _depth()
    frames = _frames(make_bag(depth=depth, depth_m=want))
    assert frames[0].depth_m.dtype == np.float32
    assert np.allclose(frames[0].depth_m, np.rint(want * 1000) / 1000, atol=1e-6)


def test_32fc1_depth_is_metres_as_recorded(make_bag: Callable[..., Path]) -> None:
    want = _depth()
    want[0, 0] = np.nan  # no return
    frames = _frames(make_bag(depth="32FC1", depth_m=want))
    got = frames[0].depth_m
    assert got[0, 0] == 0.0 and np.array_equal(got[1:], want[1:])


def test_a_depth_image_of_another_size_is_refused_in_one_line(make_bag: Callable[..., Path]) -> None:
    bag = make_bag(depth_size=(160, 90))
    with pytest.raises(InputError) as err:
        _frames(bag)
    line = err.value.one_line()
    assert line.startswith(f"{DEPTH}: the depth image is 160x90, the colour image 320x180")
    assert "--depth-camera-info" in line and "\n" not in str(err.value)


def test_aligned_intrinsics_let_a_smaller_depth_image_be_resampled(make_bag: Callable[..., Path]) -> None:
    small = np.full((90, 160), 0.5, np.float32)
    small[:, 80:] = 0.9  # the right half farther
    bag = make_bag(depth_size=(160, 90), depth_m=small, depth_info=True)
    frames = _frames(bag, depth_info="/camera/depth/camera_info")
    d = frames[0].depth_m
    assert d.shape == (180, 320)
    assert d[90, 10] == pytest.approx(0.5) and d[90, 310] == pytest.approx(0.9)


def test_no_camera_info_topic_names_what_is_missing(make_bag: Callable[..., Path]) -> None:
    with pytest.raises(InputError, match=r"no camera info topic .* --camera-info TOPIC"):
        _frames(make_bag(info=False))


def test_a_frame_without_a_depth_partner_in_the_tolerance(make_bag: Callable[..., Path]) -> None:
    bag = make_bag(depth_offset_s=0.04)
    with pytest.raises(InputError) as err:
        _frames(bag)
    assert err.value.one_line().startswith(f"{DEPTH}: no message within 0.017 s of the colour frame")
    assert len(_frames(bag, tolerance_s=0.05)) == 2


@pytest.mark.parametrize(("kw", "topic", "text"), [
    ({"colour": "yuv422"}, "/camera/color/image_raw", "unknown colour encoding 'yuv422'"),
    ({"depth": "8UC1"}, DEPTH, "unknown depth encoding '8UC1'"),
])
def test_an_unknown_encoding_names_the_topic(make_bag: Callable[..., Path], kw: dict[str, str], topic: str,
                                             text: str) -> None:
    with pytest.raises(InputError) as err:
        _frames(make_bag(**kw))
    assert err.value.one_line().startswith(f"{topic}: {text}")


def test_the_camera_pose_comes_from_a_tf_static_chain(tmp_path: Path, make_bag: Callable[..., Path]) -> None:
    from agrilogic.ros import messages as m
    from agrilogic.ros.writer import write_recording

    mount = np.eye(4)
    mount[:3, 3] = [0.1, 0.0, 1.0]
    optical = np.eye(4)
    optical[:3, :3] = [[0, 0, 1], [-1, 0, 0], [0, -1, 0]]  # z forward = the mount's x
    optical[:3, 3] = [0.02, 0.0, 0.0]
    plain = make_bag(frames=1)
    assert _frames(plain)[0].camera.T_base_camera is None  # no /tf_static: the robot's own head camera
    with open_recording(plain) as rec:
        items = [(ns, topic, msg) for topic, ns, msg in rec.messages(list(rec.topics()))]
    t0 = items[0][0]
    tf = m.tf_message([m.transform(t0, "base_link", "camera_mount", mount),
                       m.transform(t0, "camera_mount", "camera_color_optical_frame", optical)])
    chained = write_recording(tmp_path / "chained", [*items, (t0, "/tf_static", tf)])
    got = np.asarray(_frames(chained)[0].camera.T_base_camera)
    assert np.allclose(got, mount @ optical, atol=1e-9)
    assert _frames(chained)[0].camera.to_scene()["T_base_camera"] == [list(r) for r in got]
