"""Recordings for the ROS tests: synthetic ones of chosen encodings and defects (``make_bag``), and
one simulated trial (``trial``: ``sim scene`` -> ``sim run --bag``) shared by the round-trip tests.
Skipped without the ros extra; the trial needs the sim, motion and perception extras too.
"""

from __future__ import annotations

import importlib.util
import io
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

if importlib.util.find_spec("rosbags") is None or importlib.util.find_spec("mcap_ros2") is None:
    collect_ignore_glob = ["test_*.py"]  # the ros extra is not installed

W, H = 320, 180
T0_NS = 1_767_225_600 * 10**9
FX = 160.0


def gradient(w: int = W, h: int = H) -> np.ndarray:
    u = np.linspace(0, 255, w, dtype=np.float32)[None, :].repeat(h, 0)
    v = np.linspace(0, 255, h, dtype=np.float32)[:, None].repeat(w, 1)
    return np.stack([u, v, 255 - u], axis=-1).astype(np.uint8)


def _png(arr: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(arr).save(buf, format="PNG")
    return buf.getvalue()


def _jpeg(arr: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(arr).save(buf, format="JPEG", quality=95)
    return buf.getvalue()


def build_bag(path: Path, frames: int = 2, colour: str = "rgb8", depth: str = "16UC1",
              depth_size: tuple[int, int] | None = None, info: bool = True, depth_offset_s: float = 0.0,
              period_s: float = 0.1, rgb: np.ndarray | None = None, depth_m: np.ndarray | None = None,
              depth_info: bool = False, depth_topic: str = "/camera/aligned_depth_to_color/image_raw") -> Path:
    """A recording of ``frames`` RGB-D frames with the usual RealSense topic names.

    ``colour``: rgb8, bgr8, mono8, jpeg, png or an unknown encoding; ``depth``: 16UC1, 32FC1,
    png16 (a 16-bit PNG CompressedImage), compressedDepth, or an unknown encoding.
    """
    from agrilogic.ros import messages as m
    from agrilogic.ros.images import colour_fields, depth_fields
    from agrilogic.ros.writer import write_recording

    rgb = gradient() if rgb is None else rgb
    h, w = rgb.shape[:2]
    dw, dh = depth_size or (w, h)
    depth_m = np.full((dh, dw), 0.6, np.float32) if depth_m is None else depth_m
    frame = "camera_color_optical_frame"
    items: list[Any] = []
    for k in range(frames):
        ns = T0_NS + int(k * period_s * 1e9)
        if colour in ("jpeg", "png"):
            data = _jpeg(rgb) if colour == "jpeg" else _png(rgb)
            items.append((ns, "/camera/color/image_raw/compressed", m.compressed_image(ns, frame, f"rgb8; {colour} "
                                                                                       "compressed bgr8", data)))
        else:
            fields = colour_fields(rgb)
            if colour == "bgr8":
                fields["data"] = np.ascontiguousarray(rgb[:, :, ::-1]).reshape(-1)
            if colour == "mono8":
                fields.update(encoding="mono8", step=w, data=np.ascontiguousarray(rgb[:, :, 0]).reshape(-1))
            fields["encoding"] = colour if colour not in ("rgb8",) else "rgb8"
            items.append((ns, "/camera/color/image_raw", m.image(ns, frame, fields)))
        dns = ns + int(depth_offset_s * 1e9)
        mm = np.rint(np.nan_to_num(depth_m) * 1000).astype(np.uint16)
        if depth == "png16":
            items.append((dns, depth_topic + "/compressed", m.compressed_image(dns, frame, "16UC1; png", _png(mm))))
        elif depth == "compressedDepth":
            data = bytes(12) + _png(mm)
            items.append((dns, depth_topic + "/compressedDepth",
                          m.compressed_image(dns, frame, "16UC1; compressedDepth png", data)))
        else:
            fields = depth_fields(depth_m, "32FC1" if depth == "32FC1" else "16UC1")
            fields["encoding"] = depth
            items.append((dns, depth_topic, m.image(dns, frame, fields)))
        if info:
            items.append((ns, "/camera/color/camera_info", m.camera_info(ns, frame, w, h, FX, FX, w / 2, h / 2)))
        if depth_info:
            s = dw / w
            items.append((dns, "/camera/depth/camera_info",
                          m.camera_info(dns, frame, dw, dh, FX * s, FX * s, dw / 2, dh / 2)))
    return write_recording(path, items)


@pytest.fixture
def make_bag(tmp_path: Path) -> Callable[..., Path]:
    counter = iter(range(1000))

    def make(**kw: Any) -> Path:
        return build_bag(tmp_path / f"bag{next(counter)}", **kw)

    return make


@dataclass(frozen=True)
class Trial:
    bundle: Path
    plan: Path
    bag: Path
    root: Path


def _have(*mods: str) -> bool:
    return all(importlib.util.find_spec(x) is not None for x in mods)


@pytest.fixture(scope="session")
def trial(tmp_path_factory: pytest.TempPathFactory) -> Trial:
    """``sim scene`` (320x180) -> ``agrilogic plan`` on its scene -> ``sim run --bag`` with the robot arms."""
    if not _have("mujoco", "pinocchio", "torch"):
        pytest.skip("the round trip needs the sim, motion and perception extras")
    import json
    import subprocess
    import sys

    root = tmp_path_factory.mktemp("trial")
    bundle, plan, bag = root / "scene", root / "plan.json", root / "trial"

    def agrilogic(*argv: str) -> str:
        # a process of its own: importing torchvision after an EGL render in one process can crash it
        done = subprocess.run([sys.executable, "-m", "agrilogic", *argv], capture_output=True, text=True,
                              timeout=600, env={**os.environ, "MUJOCO_GL": "egl"})
        assert done.returncode in (0, 1), done.stderr
        return done.stdout

    agrilogic("sim", "scene", "--seed", "3", "--scenario", "ripe_leaf_occluded", "--out", str(bundle),
              "--width", str(W), "--height", str(H))
    plan.write_text(json.dumps(json.loads(agrilogic("plan", str(bundle / "scene.json"), "--json"))["plan"]),
                    encoding="utf-8")
    agrilogic("sim", "run", str(bundle), str(plan), "--no-record", "--bag", str(bag))
    assert bag.is_dir()
    return Trial(bundle, plan, bag, root)


def read_mcap(bag: Path) -> list[tuple[str, int, Any]]:
    """(topic, log time, decoded message) of every message, read with mcap-ros2-support: the
    independent reader (the recordings are written with rosbags)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    files = sorted(bag.glob("*.mcap")) if bag.is_dir() else [bag]
    assert len(files) == 1, files
    out = []
    with files[0].open("rb") as f:
        for _schema, channel, message, decoded in make_reader(
                f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(log_time_order=True):
            out.append((channel.topic, int(message.log_time), decoded))
    return out


@pytest.fixture
def read_back() -> Callable[[Path], list[tuple[str, int, Any]]]:
    return read_mcap


@pytest.fixture
def rgb_ref() -> np.ndarray:
    """The colour image ``make_bag`` records by default."""
    return gradient()
