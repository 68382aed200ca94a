"""``sim scene`` -> ``sim run`` -> ``sim view`` through argparse, and bad input."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.sim.cli import add_sim_parser


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_sim_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return int(args.func(args))


def test_scene_run_view(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "b"
    assert _run(["sim", "scene", "--seed", "1", "--scenario", "ripe_free", "--out", str(out),
                 "--width", "320", "--height", "180"]) == 0
    gt = json.loads((out / "gt.json").read_text())
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"task": "harvest", "target_id": gt["target_id"],
                                "cooperation": False, "actions": [
                                    {"primitive": "approach", "arm": "primary",
                                     "object_id": gt["target_id"]}]}))
    code = _run(["sim", "run", str(out), str(plan), "--json"])
    outcome = json.loads(capsys.readouterr().out.split("\n", 1)[1])
    assert code == 0 and outcome["outcome"] == "success_safe"
    assert (out / "trial" / "frames.npz").is_file()
    assert _run(["sim", "view", str(out), "--out", str(tmp_path / "t.gif")]) == 0
    assert (tmp_path / "t.gif").stat().st_size > 0


def test_bad_input_raises_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="unknown scenario"):
        _run(["sim", "scene", "--seed", "1", "--scenario", "jungle", "--out", str(tmp_path)])
    with pytest.raises(InputError, match="not a scene bundle"):
        _run(["sim", "run", str(tmp_path / "none"), str(tmp_path / "p.json")])
