"""``bag plan`` end to end: the round trip sim scene -> sim run --bag -> bag plan against
sgg predict + plan on the same frame, the output read back with the independent reader
(mcap-ros2-support), and an interrupted run resumed without planning a frame twice."""

from __future__ import annotations

import contextlib
import io
import json
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from agrilogic.cli import main
from agrilogic.ros.decisions import DECISION_TYPES


def _json_out(argv: list[str]) -> tuple[int, Any]:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(argv)
    return rc, json.loads(buf.getvalue())


def test_round_trip_decides_as_sgg_predict_and_plan_on_the_same_frame(
        trial: Any, tmp_path: Path, read_back: Callable[[Path], list[tuple[str, int, Any]]]) -> None:
    out = tmp_path / "decided"
    assert main(["bag", "plan", str(trial.bag), "--out", str(out), "--copy-inputs", "--quiet"]) == 0
    pred = tmp_path / "pred.json"
    assert main(["sgg", "predict", str(trial.bundle / "rgb.png"), "--out", str(pred)]) == 0
    _, reference = _json_out(["plan", str(pred), "--json"])

    messages = read_back(out)  # the independent reader: rosbags wrote it
    decoded = {topic: msg for topic, _, msg in messages}
    counts = Counter(topic for topic, _, _ in messages)
    plan = json.loads(decoded["/agrilogic/plan"].data)
    verdict = json.loads(decoded["/agrilogic/verdict"].data)
    assert plan["plan"] == reference["plan"] and plan["plan"] is not None
    assert plan["verification"] == reference["verification"]
    assert verdict["valid"] == reference["verification"]["valid"]
    # every decision topic once, the source's topics copied (its own decision topics replaced by ours)
    source = Counter(topic for topic, _, _ in read_back(trial.bag))
    assert counts == {**source, **dict.fromkeys(DECISION_TYPES, 1)}
    scene = json.loads(decoded["/agrilogic/scene_graph"].data)
    predicted = json.loads(pred.read_text())
    assert [o["class"] for o in scene["objects"]] == [o["class"] for o in predicted["objects"]]
    # both read the aligned depth image: the fused relation source (the bag's depth in mm, the bundle's in m)
    assert scene["perception"]["relations"] == predicted["perception"]["relations"] == "fused"
    sphere = next(mk for mk in decoded["/agrilogic/markers"].markers if mk.ns == "objects")
    placed = {o["id"]: o for o in scene["objects"]}[sphere.id]
    assert sphere.header.frame_id == "camera_color_optical_frame"
    assert [sphere.pose.position.x, sphere.pose.position.y, sphere.pose.position.z] == placed["center_3d"]
    image = decoded["/camera/color/image_raw"]
    assert (image.header.stamp.sec, image.header.stamp.nanosec) == (decoded["/agrilogic/plan"].data and
                                                                    (sphere.header.stamp.sec,
                                                                     sphere.header.stamp.nanosec))
    summary = [json.loads(line) for line in (out / "frames.jsonl").read_text().splitlines()]
    assert len(summary) == 1 and summary[0]["decision"]["task"] == reference["plan"]["task"]
    assert summary[0]["valid"] == reference["verification"]["valid"]


def test_relations_learned_reads_no_depth_and_decides_as_sgg_predict_learned(trial: Any, tmp_path: Path,
        read_back: Callable[[Path], list[tuple[str, int, Any]]]) -> None:
    out = tmp_path / "learned"
    assert main(["bag", "plan", str(trial.bag), "--out", str(out), "--relations", "learned", "--quiet"]) == 0
    pred = tmp_path / "pred.json"
    assert main(["sgg", "predict", str(trial.bundle / "rgb.png"), "--relations", "learned", "--out", str(pred)]) == 0
    decoded = {topic: msg for topic, _, msg in read_back(out)}
    scene = json.loads(decoded["/agrilogic/scene_graph"].data)
    predicted = json.loads(pred.read_text())
    assert scene["perception"] == predicted["perception"] and "relations" not in scene["perception"]  # RGB only
    key = [(r["subject"], r["predicate"], r["object"]) for r in predicted["relations"]]
    assert [(r["subject"], r["predicate"], r["object"]) for r in scene["relations"]] == key


def _two_frame_bag(trial: Any, path: Path) -> Path:
    """The trial's observation twice, 0.1 s apart, with /tf_static (the camera's pose in base_link)."""
    from agrilogic.ros.sim_bag import START_NS, camera_items, static_items
    from agrilogic.ros.writer import write_recording
    from agrilogic.sim.bundle import read_bundle

    bundle = read_bundle(trial.bundle)
    camera = bundle.scene["camera"]
    items = [it for k in range(2) for it in camera_items(START_NS + k * 100_000_000, np.asarray(bundle.rgb),
                                                         np.asarray(bundle.depth_m), camera)]
    return write_recording(path, items + static_items(camera, None))


def test_an_interrupted_run_resumes_without_losing_or_redoing_frames(
        trial: Any, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str],
        read_back: Callable[[Path], list[tuple[str, int, Any]]]) -> None:
    import agrilogic.ros.pipeline as pipeline

    bag, out = _two_frame_bag(trial, tmp_path / "two"), tmp_path / "out"
    # the camera-facing orientation only: the same decision and verdict (infeasible) as the default
    # tilts, found without their exhaustive search (about 1.5 s a frame instead of 13 s)
    argv = ["bag", "plan", str(bag), "--out", str(out), "--feasibility", "--tool-tilts", "none"]
    real, calls = pipeline.plan_frame, []

    def interrupted_at_the_second(p: Any, frame: Any) -> Any:
        calls.append(frame.scene_id)
        if len(calls) == 2:
            raise KeyboardInterrupt  # Ctrl-C while the second frame is planned
        return real(p, frame)

    monkeypatch.setattr(pipeline, "plan_frame", interrupted_at_the_second)
    assert main(argv) == 130
    assert not out.exists() and len(list((tmp_path / "out.partial" / "frames").glob("*.json"))) == 1
    assert capsys.readouterr().err.startswith("bag plan: frame 1/2 at 0.000 s: ")  # a log: one line per frame
    calls.clear()
    monkeypatch.setattr(pipeline, "plan_frame", lambda p, f: calls.append(f.scene_id) or real(p, f))
    from motion.feasibility import FeasibilityGate

    screen, screens = FeasibilityGate.screen_plan, []
    monkeypatch.setattr(FeasibilityGate, "screen_plan", lambda *a, **k: screens.append(1) or screen(*a, **k))

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    terminal = Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    assert main(argv) == 0
    assert calls == ["frame-000001"]  # only the frame that was not decided yet
    assert screens == [1]  # the planner's --feasibility screening is the frame's motion block: not redone
    err = terminal.getvalue()
    assert "resuming: 1 of 2 frames already decided" in err
    assert "\r\033[Kbag plan: frame 2/2 at 0.100 s: " in err and err.endswith("frames/s)\n")  # redrawn in place
    assert not (tmp_path / "out.partial").exists()
    lines = [json.loads(line) for line in (out / "frames.jsonl").read_text().splitlines()]
    assert [x["frame"] for x in lines] == [0, 1] and lines[0]["decision"] == lines[1]["decision"]
    topics = Counter(topic for topic, _, _ in read_back(out))
    assert topics["/agrilogic/plan"] == 2
    if lines[0]["feasible"]:  # a screened, feasible plan carries its joint paths
        assert topics["/agrilogic/trajectory/right"] + topics["/agrilogic/trajectory/left"] >= 2
