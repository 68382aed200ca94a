"""agrilogic.sim.commands: ``sim scene`` -> ``sim run`` (robot and proxy arms) -> ``sim view``, and bad input."""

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
    out = tmp_path / "b"
    assert _run(["sim", "scene", "--seed", "2", "--scenario", "ripe_leaf_occluded", "--out",
                 str(out), "--width", "320", "--height", "180"]) == 0
    gt = json.loads((out / "gt.json").read_text())
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"task": "harvest", "target_id": gt["target_id"],
                                "cooperation": True, "actions": [
                                    {"primitive": "push", "arm": "secondary",
                                     "object_id": gt["flexible_occluders"][0],
                                     "displacement": 0.08},
                                    {"primitive": "approach", "arm": "primary",
                                     "object_id": gt["target_id"]}]}))
    return out, plan


def _outcome(capsys: pytest.CaptureFixture[str]) -> dict:
    return json.loads(capsys.readouterr().out.split("\n", 1)[1])


@pytest.mark.skipif(not HAS_MOTION, reason="the robot arms need the motion extra")
def test_scene_run_with_the_robot_then_view(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    out, plan = _bundle_and_plan(tmp_path)
    code = _run(["sim", "run", str(out), str(plan), "--json", "--frame-every", "1.0"])
    outcome = _outcome(capsys)
    assert code == 0 and outcome["outcome"] == "success_safe" and outcome["mode"] == "robot"
    assert (out / "trial" / "frames.npz").is_file()
    assert _run(["sim", "view", str(out), "--out", str(tmp_path / "t.gif")]) == 0
    assert (tmp_path / "t.gif").read_bytes()[:4] == b"GIF8"
    assert not list(tmp_path.glob(".t.gif.*")), "the atomic write left a temporary file"
    with pytest.raises(InputError, match="file not found"):
        _run(["sim", "run", str(out), str(plan), "--robot", str(tmp_path / "none.urdf")])


def test_proxy_arms_still_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, plan = _bundle_and_plan(tmp_path)
    code = _run(["sim", "run", str(out), str(plan), "--arms", "proxy", "--json",
                 "--no-record"])
    outcome = _outcome(capsys)
    assert outcome["mode"] == "kinematic_proxy" and not outcome["aborted"]
    assert code == (0 if outcome["success"] else 1)
    assert [a["primitive"] for a in outcome["actions"]] == ["push", "approach"]
    assert all(a["reached"] for a in outcome["actions"])


def test_bad_input_raises_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="unknown scenario"):
        _run(["sim", "scene", "--seed", "1", "--scenario", "jungle", "--out", str(tmp_path)])
    with pytest.raises(InputError, match="not a scene bundle"):
        _run(["sim", "run", str(tmp_path / "none"), str(tmp_path / "p.json")])


def test_scene_skips_a_draw_with_no_room_for_the_planted_truss(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Seed 182's variant 0 cannot be planted: ``sim scene`` writes variant 1 (exit 0), where it
    stopped with "densities: no room left in the canopy ..." (exit 2) before."""
    assert _run(["sim", "scene", "--seed", "182", "--scenario", "ripe_leaf_occluded", "--out",
                 str(tmp_path / "b"), "--width", "160", "--height", "90"]) == 0
    assert "ripe_leaf_occluded variant 1: task=harvest" in capsys.readouterr().out
    assert json.loads((tmp_path / "b" / "scene.json").read_text())["sim"]["variant"] == 1


def test_an_invalid_plan_is_never_executed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, plan = _bundle_and_plan(tmp_path)
    good = json.loads(plan.read_text())
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**good, "actions": list(reversed(good["actions"]))}))
    code = _run(["sim", "run", str(out), str(bad), "--arms", "proxy", "--json", "--no-record"])
    outcome = _outcome(capsys)
    assert code == 1 and outcome["aborted"] and outcome["abort_code"] == "invalid_plan"
    assert outcome["actions"] == [] and outcome["time_s"] == 0.0
    assert any(r.startswith("sequence/push_after_approach") for r in outcome["abort_reasons"])
    assert json.loads((out / "trial" / "outcome.json").read_text())["abort_code"] == "invalid_plan"


def test_a_failure_prints_the_criterion_it_missed_with_its_numbers(tmp_path: Path,
                                                                    capsys: pytest.CaptureFixture[str]) -> None:
    from agrilogic.sim.commands import _report
    from agrilogic.sim.outcome import ActionResult, ExecConfig, Outcome

    actions = (ActionResult(0, "push", "secondary", 43, (0.5, 0.0, 1.0), True, 0.004, 4.0),
               ActionResult(1, "approach", "primary", 42, (0.5, 0.1, 1.0), True, 0.003, 9.0))
    failed = Outcome("failure", False, False, False, (), actions, (), 9.47, 0.69, 0.68, mode="robot",
                     success_rule="access", robot="arm (embedded)")
    args = argparse.Namespace(bundle=str(tmp_path), json=False)
    assert _report(args, failed, tmp_path, ExecConfig()) == 1
    assert capsys.readouterr().out == (
        "failure in 9.47 s simulated with arm (embedded) (push(secondary, 43): reached, approach(primary, 42): "
        "reached); failure: the push moved the target's visible fraction 0.69 -> 0.68, short of the required "
        "+0.10\n")
    assert json.loads((tmp_path / "trial" / "outcome.json").read_text())["outcome"] == "failure"
