"""``agrilogic sim run --loop closed --max-pushes N`` (agrilogic/sim/commands.py, push_loop.py)."""

from __future__ import annotations

import argparse
import importlib.util
import json
from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.sim.cli import add_sim_parser

HAS_MOTION = all(importlib.util.find_spec(m) for m in ("pinocchio", "ompl"))


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_sim_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return int(args.func(args))


def _bundle_and_plan(tmp_path: Path) -> tuple[Path, Path]:
    out = tmp_path / "b"  # seed 8: the first push leaves the target hidden (tests/sim/test_push_loop.py)
    assert _run(["sim", "scene", "--seed", "8", "--scenario", "ripe_leaf_occluded", "--out", str(out),
                 "--width", "320", "--height", "180"]) == 0
    gt = json.loads((out / "gt.json").read_text())
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"task": "harvest", "target_id": gt["target_id"], "cooperation": True, "actions": [
        {"primitive": "push", "arm": "secondary", "object_id": gt["flexible_occluders"][0]},
        {"primitive": "approach", "arm": "primary", "object_id": gt["target_id"]}]}))
    return out, plan


@pytest.mark.skipif(not HAS_MOTION, reason="the robot arms need the motion extra")
def test_sim_run_closed_loop_revises_and_records_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, plan = _bundle_and_plan(tmp_path)
    assert _run(["sim", "run", str(out), str(plan), "--json", "--no-record"]) == 1  # single shot fails
    capsys.readouterr()
    assert _run(["sim", "run", str(out), str(plan), "--json", "--no-record", "--loop", "closed",
                 "--push-direction", "clearing"]) == 0  # the earlier order: its first push leaves the target hidden
    outcome = json.loads((out / "trial" / "outcome.json").read_text())
    assert outcome["loop"]["protocol"] == "closed" and outcome["loop"]["end"] == "clear"
    assert len(outcome["pushes"]) == 2 and outcome["success_rule"] == "approach_access"
    capsys.readouterr()  # the closed loop's default, ranked, clears with its first push here
    assert _run(["sim", "run", str(out), str(plan), "--json", "--no-record", "--loop", "closed"]) == 0
    ranked = json.loads((out / "trial" / "outcome.json").read_text())
    assert ranked["loop"]["end"] == "clear" and len(ranked["pushes"]) == 1


def test_sim_run_closed_loop_needs_the_robot_and_a_sane_bound(tmp_path: Path) -> None:
    out, plan = _bundle_and_plan(tmp_path)
    with pytest.raises(InputError, match="--arms robot"):
        _run(["sim", "run", str(out), str(plan), "--arms", "proxy", "--loop", "closed"])
    with pytest.raises(InputError, match="1..5"):
        _run(["sim", "run", str(out), str(plan), "--max-pushes", "9"])


@pytest.mark.skipif(not HAS_MOTION, reason="the robot arms need the motion extra")
def test_sim_run_at_max_pushes_approach_approaches_after_the_last_push(tmp_path: Path) -> None:
    out, plan = _bundle_and_plan(tmp_path)  # seed 8: the first push leaves the target hidden
    _run(["sim", "run", str(out), str(plan), "--json", "--no-record", "--loop", "closed", "--max-pushes", "1",
          "--at-max-pushes", "approach", "--push-direction", "clearing"])
    outcome = json.loads((out / "trial" / "outcome.json").read_text())
    assert outcome["loop"]["end"] == "max_pushes" and outcome["loop"]["approached_uncleared"] is True
    assert [a["primitive"] for a in outcome["actions"]] == ["push", "approach"]


@pytest.mark.skipif(not HAS_MOTION, reason="the robot arms need the motion extra")
def test_sim_run_aims_the_uncleared_approach_unless_told_not_to(tmp_path: Path) -> None:
    """--aim (agrilogic/sim/aim.py): under --loop closed the outcome records the looks after the
    uncleared approach (the default, access: none where it arrives clear); --aim none records no aim;
    --aim access needs the closed loop."""
    out, plan = _bundle_and_plan(tmp_path)  # seed 8: the first push leaves the target hidden
    argv = ["sim", "run", str(out), str(plan), "--json", "--no-record", "--loop", "closed", "--max-pushes", "1",
            "--at-max-pushes", "approach", "--push-direction", "clearing"]
    _run(argv)
    aimed = json.loads((out / "trial" / "outcome.json").read_text())
    assert aimed["loop"]["aim"] == "access" and isinstance(aimed["loop"]["aims"], list), aimed["loop"]
    assert aimed["loop"]["aims"] or aimed["access"]["clear"]  # it looks again only where a leaf was met
    assert all(a["at"] == "after_approach" for a in aimed["loop"]["aims"])
    _run([*argv, "--aim", "none"])
    plain = json.loads((out / "trial" / "outcome.json").read_text())
    assert "aim" not in plain["loop"] and "aims" not in plain["loop"]
    with pytest.raises(InputError, match="--loop closed"):
        _run(["sim", "run", str(out), str(plan), "--aim", "access"])
