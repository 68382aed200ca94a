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
        if source in ("geometric", "fused"):
            extra += ["--depth", str(b / "depth.npy"), "--camera", str(b / "scene.json")]
        res = _agrilogic("sgg", "predict", b / "rgb.png", "--out", tmp_path / f"{source}.json", *extra)
        assert res.returncode == 0, res.stderr[-2000:]
        out[source] = (tmp_path / f"{source}.json").read_bytes()
    assert out["learned"] == out["default"]  # learned stays what it was, byte for byte
    geo, fused = json.loads(out["geometric"]), json.loads(out["fused"])
    assert geo["perception"]["relations"] == "geometric" and fused["perception"]["relations"] == "fused"
    assert geo["objects"] == json.loads(out["learned"])["objects"]  # the same detections, other relations
    assert geo["relations"] != json.loads(out["learned"])["relations"]
    assert _agrilogic("plan", tmp_path / "fused.json").returncode in (0, 1)  # a plan came out, no error
