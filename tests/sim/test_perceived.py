"""A perceived scene grounded in the simulation: depth placement, IoU matching, ``sim run --scene``."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

from agrilogic.sim.cli import add_sim_parser
from agrilogic.sim.perceived import ground_perceived

CAMERA = {"fx": 100.0, "fy": 100.0, "cx": 50.0, "cy": 40.0}


def _gt() -> dict:
    return {"camera": CAMERA, "image": "rgb.png", "objects": [
        {"id": 7, "bbox": [10, 10, 30, 30], "sim_part": 3, "visible_fraction": 0.8},
        {"id": 8, "bbox": [60, 10, 80, 30], "sim_part": 4, "visible_fraction": 0.4}]}


def test_detections_are_placed_from_depth_and_matched_by_iou() -> None:
    depth = np.full((80, 100), 0.6)
    depth[10:30, 10:30] = 0.5
    raw = {"objects": [{"id": 1, "bbox": [11, 11, 31, 31]},  # shows part 3 (IoU 0.82)
                       {"id": 2, "bbox": [40, 50, 45, 60]}]}  # nothing there: a false detection
    out = ground_perceived(raw, _gt(), depth)
    a, b = out["objects"]
    assert (a["gt_id"], a["sim_part"], a["visible_fraction"]) == (7, 3, 0.8)
    assert a["depth"] == pytest.approx(0.5)
    assert a["center_3d"] == pytest.approx([(21 - 50) / 100 * 0.5, (21 - 40) / 100 * 0.5, 0.5], abs=1e-4)
    assert b["sim_part"] is None and b["visible_fraction"] == 0.0 and "gt_id" not in b
    assert out["camera"] == CAMERA


def test_a_perceived_leaf_is_placed_at_its_front_surface_not_at_the_film_behind_it() -> None:
    depth = np.full((80, 100), 2.6)  # the film
    depth[10:60, 10:18] = 0.55  # a slanted blade: a sixth of its box
    raw = {"objects": [{"id": 1, "class": "leaf", "bbox": [10, 10, 58, 60]},
                       {"id": 2, "class": "fruit", "bbox": [10, 10, 58, 60]}]}
    leaf, fruit = ground_perceived(raw, _gt(), depth)["objects"]
    assert leaf["depth"] == pytest.approx(0.55)
    assert fruit["depth"] == pytest.approx(2.6)  # a solid object keeps the box median


def test_the_error_model_is_matched_by_id() -> None:
    out = ground_perceived({"objects": [{"id": 8, "bbox": [0, 0, 5, 5]}]}, _gt(), np.zeros((80, 100)), by_id=True)
    assert out["objects"][0]["sim_part"] == 4  # same id, whatever the box
    assert out["objects"][0]["depth"] == 0.5  # no valid depth: the fallback


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_sim_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return int(args.func(args))


def test_sim_run_executes_a_plan_on_a_perceived_scene(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "b"
    assert _run(["sim", "scene", "--seed", "0", "--scenario", "ripe_free", "--out", str(out),
                 "--width", "320", "--height", "180"]) == 0
    gt = json.loads((out / "gt.json").read_text())
    scene = json.loads((out / "scene.json").read_text())
    # a "perceived" copy: new ids (offset by 100), boxes one pixel off, no simulator keys
    perceived = {"scene_id": "perceived", "objects": [], "relations": []}
    for o in scene["objects"]:
        x1, y1, x2, y2 = o["bbox"]
        perceived["objects"].append({"id": o["id"] + 100, "class": o["class"], "attributes": o["attributes"],
                                     "score": 0.9, "bbox": [x1 + 1, y1, x2 + 1, y2]})
    path = tmp_path / "perceived.json"
    path.write_text(json.dumps(perceived))
    target = gt["target_id"] + 100
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"task": "harvest", "target_id": target, "cooperation": False,
                                "actions": [{"primitive": "approach", "arm": "primary", "object_id": target}],
                                "evidence": {"attributes": [[target, "ripe"]], "relations": []}}))
    code = _run(["sim", "run", str(out), str(plan), "--scene", str(path), "--arms", "proxy", "--json",
                 "--no-record"])
    outcome = json.loads(capsys.readouterr().out.split("\n", 1)[1])
    assert not outcome["aborted"] and outcome["actions"][0]["reached"], outcome
    assert code == (0 if outcome["success"] else 1)
    # the same plan on the bundle's own ids names an object that is not there: never executed
    assert _run(["sim", "run", str(out), str(plan), "--arms", "proxy", "--json", "--no-record"]) == 1
