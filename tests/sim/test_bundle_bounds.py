"""A bundle's images and arrays are bounded from their headers before they are decoded (issue #31);
the rest of read_bundle: test_bundle.py."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from agrilogic.errors import InputError
from agrilogic.sim.bundle import read_bundle
from tests.perception.test_image_io import png_declaring


def _bundle(root: Path) -> Path:
    root.mkdir()
    (root / "scene.json").write_text(json.dumps({"scene_id": "s", "sim": {"seed": 1}, "objects": [], "relations": []}))
    (root / "gt.json").write_text("{}")
    Image.new("RGB", (8, 6)).save(root / "rgb.png")
    np.save(root / "depth.npy", np.zeros((6, 8), np.float32))
    np.save(root / "seg.npy", np.zeros((6, 8), np.int32))
    return root


def test_a_small_bundle_reads(tmp_path: Path) -> None:
    bundle = read_bundle(_bundle(tmp_path / "b"))
    assert bundle.rgb.shape == (6, 8, 3) and bundle.depth_m.shape == (6, 8)


@pytest.mark.parametrize("name", ["rgb.png", "depth.npy", "seg.npy"])
def test_an_oversized_file_is_one_line_before_decoding(tmp_path: Path, name: str) -> None:
    root = _bundle(tmp_path / "b")
    if name == "rgb.png":
        (root / name).write_bytes(png_declaring(20000, 20000))
    else:
        with (root / name).open("wb") as f:
            np.lib.format.write_array_header_1_0(f, {"descr": "<f4", "fortran_order": False, "shape": (30000, 30000)})
    with pytest.raises(InputError, match="at most") as exc:
        read_bundle(root)
    assert name in exc.value.one_line() and "\n" not in exc.value.one_line()
