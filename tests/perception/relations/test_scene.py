"""perception/relations/scene.py through ``agrilogic sgg predict --relations``: a rendered sim bundle
(rgb.png, depth.npy, scene.json) in, an admitted scene out; bad depth input is one line, exit 2.

The end-to-end steps run in their own processes: torchvision must not be imported after a MuJoCo
EGL render in the same process (docs/perception.md)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from perception.cli import main


def _agrilogic(*args: str | Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1"}
    return subprocess.run([sys.executable, "-m", "agrilogic", *map(str, args)], capture_output=True, text=True,
                          env=env, timeout=600, check=False)


def test_depth_relations_without_depth_are_refused_in_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]
                                                               ) -> None:
    image = tmp_path / "rgb.png"
    image.write_bytes(b"not read: the options are checked first")
    assert main(["sgg", "predict", str(image), "--relations", "geometric"]) == 2
    err = capsys.readouterr().err
    assert "need the aligned depth image" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    np.save(tmp_path / "depth.npy", np.ones((4, 4)))
    assert main(["sgg", "predict", str(image), "--relations", "fused", "--depth", str(tmp_path / "depth.npy")]) == 2
    assert "--depth and --camera go together" in capsys.readouterr().err
    (tmp_path / "cam.json").write_text('{"camera": {"fx": 1, "fy": 1, "cx": 0}}', encoding="utf-8")
    assert main(["sgg", "predict", str(image), "--relations", "fused", "--depth", str(tmp_path / "depth.npy"),
                 "--camera", str(tmp_path / "cam.json")]) == 2
    assert "camera 'cy' must be a number" in capsys.readouterr().err
    np.save(tmp_path / "bad.npy", np.ones((2, 2, 2)))
    assert main(["sgg", "predict", str(image), "--relations", "fused", "--depth", str(tmp_path / "bad.npy"),
                 "--camera", str(tmp_path / "cam.json")]) == 2
    assert "expected a 2-D depth image" in capsys.readouterr().err


def test_predict_with_each_source_on_a_rendered_bundle(tmp_path: Path) -> None:
    pytest.importorskip("torch")
    pytest.importorskip("mujoco")
    pytest.importorskip("efficientnet_lite_pytorch")
    b = tmp_path / "b"
    made = _agrilogic("sim", "scene", "--seed", "5", "--scenario", "ripe_leaf_occluded", "--out", b,
                      "--width", "320", "--height", "180")
    assert made.returncode == 0, made.stderr[-2000:]
    out = {}
    for source in ("default", "learned", "geometric", "fused"):
        extra = [] if source == "default" else ["--relations", source]
        if source == "geometric":  # given explicitly; fused finds the bundle's own
            extra += ["--depth", str(b / "depth.npy"), "--camera", str(b / "scene.json")]
        res = _agrilogic("sgg", "predict", b / "rgb.png", "--out", tmp_path / f"{source}.json", *extra)
        assert res.returncode == 0, res.stderr[-2000:]
        out[source] = (tmp_path / f"{source}.json").read_bytes()
    assert out["fused"] == out["default"]  # a bundle's rgb.png: its depth.npy and scene.json, fused
    assert "relations" not in json.loads(out["learned"])["perception"]  # learned: what it was before the option
    geo, fused = json.loads(out["geometric"]), json.loads(out["fused"])
    assert geo["perception"]["relations"] == "geometric" and fused["perception"]["relations"] == "fused"
    assert geo["objects"] == json.loads(out["learned"])["objects"]  # the same detections, other relations
    assert geo["relations"] != json.loads(out["learned"])["relations"]
    assert _agrilogic("plan", tmp_path / "fused.json").returncode in (0, 1)  # a plan came out, no error


def test_the_default_source_follows_the_depth_image(tmp_path: Path) -> None:
    import argparse

    from perception.commands import _depth_view

    def args(image: Path, **kw: object) -> argparse.Namespace:
        return argparse.Namespace(**{"image": str(image), "depth": None, "camera": None, "relations": None, **kw})

    plain = args(tmp_path / "photo.png")
    assert _depth_view(plain) is None and plain.relations == "learned"  # no depth image: the RGB-only head
    bundle = tmp_path / "b"
    bundle.mkdir()
    np.save(bundle / "depth.npy", np.ones((4, 6)))
    (bundle / "scene.json").write_text(json.dumps({"scene_id": "sim-1", "sim": {}, "camera": {
        "fx": 5.0, "fy": 5.0, "cx": 3.0, "cy": 2.0}}), encoding="utf-8")
    found = args(bundle / "rgb.png")
    view = _depth_view(found)
    assert found.relations == "fused" and view is not None and view.shape == (4, 6)  # the bundle's own depth
    kept = args(bundle / "rgb.png", relations="learned")
    assert _depth_view(kept) is None and kept.relations == "learned"  # learned stays reproducible
