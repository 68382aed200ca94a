"""``--pixel-objects MODEL`` (perception/pixels): made by ``sim pixel-model``, used by ``sgg predict``
and ``campaign --perception sgg``; bad input is one line and exit 2.

Each command runs in its own process (torchvision must not be imported after a MuJoCo EGL render
in the same process, docs/perception.md)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.trial.spec import TrialConfig

TrialFromArgs = Callable[..., TrialConfig]  # the trial_from_args fixture (conftest.py)

ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"), "OMP_NUM_THREADS": "1"}


def _run(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "agrilogic", *argv], capture_output=True, text=True, env=ENV,
                          timeout=900, check=False)


def test_without_the_option_a_trial_is_defined_as_before(trial_from_args: TrialFromArgs) -> None:
    trial = trial_from_args("--perception", "sgg")
    assert trial.pixel_objects is None and "pixel_objects" not in trial.to_json()


def test_the_option_needs_depth_relations_and_a_pixel_model(tmp_path: Path, trial_from_args: TrialFromArgs) -> None:
    with pytest.raises(InputError, match="--pixel-objects"):
        trial_from_args("--perception", "gt", "--pixel-objects", "m.pt")
    with pytest.raises(InputError, match="--pixel-objects"):
        trial_from_args("--perception", "sgg", "--relations", "learned", "--pixel-objects", "m.pt")
    pytest.importorskip("torch")
    with pytest.raises(InputError, match="no such pixel model file"):
        trial_from_args("--perception", "sgg", "--pixel-objects", str(tmp_path / "none.pt"))
    (tmp_path / "x.pt").write_text("{}")
    with pytest.raises(InputError, match="not a pixel model file"):
        trial_from_args("--perception", "sgg", "--pixel-objects", str(tmp_path / "x.pt"))


@pytest.fixture(scope="module")
def pixel_model(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A pixel model made by the command a user runs, on one seed and a few steps."""
    pytest.importorskip("torch")
    pytest.importorskip("mujoco")
    path = tmp_path_factory.mktemp("pixels") / "pixels.pt"
    made = _run("sim", "pixel-model", str(path), "--seeds", "5000:5001", "--steps", "3", "--width", "320",
                "--height", "180")
    assert made.returncode == 0, made.stderr[-2000:]
    assert "pixel model" in made.stdout and path.is_file()
    return path


def test_sim_pixel_model_refuses_bad_arguments_in_one_line(tmp_path: Path) -> None:
    for argv in (["--seeds", "3:1"], ["--steps", "0"]):
        bad = _run("sim", "pixel-model", str(tmp_path / "m.pt"), *argv)
        assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    assert not (tmp_path / "m.pt").exists()
    folder = _run("sim", "pixel-model", str(tmp_path), "--steps", "1")
    assert folder.returncode == 2 and folder.stderr.strip() == f"agrilogic: error: MODEL: {tmp_path} is a folder; " \
                                                               "give the model file to write"


def test_sgg_predict_and_a_campaign_add_the_pixel_objects(tmp_path: Path, pixel_model: Path) -> None:
    pytest.importorskip("efficientnet_lite_pytorch")
    bundle = tmp_path / "b"
    made = _run("sim", "scene", "--seed", "3", "--out", str(bundle), "--width", "320", "--height", "180")
    assert made.returncode == 0, made.stderr[-2000:]
    out = tmp_path / "pred.json"
    pred = _run("sgg", "predict", str(bundle / "rgb.png"), "--pixel-objects", str(pixel_model), "--threads", "1",
                "--out", str(out))
    assert pred.returncode == 0, pred.stderr[-2000:]
    scene = json.loads(out.read_text())
    added = scene["perception"]["pixel_objects"]
    assert set(added) == {"fruits", "leaves"} and all(isinstance(v, int) and v >= 0 for v in added.values())
    assert scene["perception"]["relations"] == "fused"
    learned = _run("sgg", "predict", str(bundle / "rgb.png"), "--relations", "learned", "--pixel-objects",
                   str(pixel_model), "--threads", "1")
    assert learned.returncode == 2 and "--relations geometric or fused" in learned.stderr
    run = tmp_path / "run"
    camp = _run("campaign", "--trials", "1", "--planner", "rules", "--mix", "ripe_leaf_occluded=1", "--perception",
                "sgg", "--pixel-objects", str(pixel_model), "--arms", "proxy", "--no-execute", "--out", str(run),
                "--no-progress", "--width", "320", "--height", "180")
    assert camp.returncode == 0, camp.stderr[-2000:]
    (record,) = [json.loads(line) for line in (run / "trials.jsonl").read_text().splitlines()]
    assert record["config"]["pixel_objects"] == str(pixel_model)
    assert set(record["scene"]["predicted"]["perception"]["pixel_objects"]) == {"fruits", "leaves"}
    trial = json.loads((run / "campaign.json").read_text())["trial"]
    assert trial["pixel_objects"] == str(pixel_model) and len(trial["pixel_objects_sha256"]) == 64
