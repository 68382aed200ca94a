"""``agrilogic campaign`` (agrilogic.eval.campaign.commands): a run that reports, bad options in one line."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.errors import InputError  # noqa: E402
from agrilogic.eval.campaign.cli import add_campaign_parser  # noqa: E402
from agrilogic.eval.records.log import load_campaign  # noqa: E402
from agrilogic.eval.records.log_writer import LOG_NAME  # noqa: E402


def cli(*argv: str | Path) -> int:
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_campaign_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["campaign", *map(str, argv)])
    return int(args.func(args))


def test_cli_runs_and_reports(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cli"
    code = cli("--trials", "1", "--planner", "rules", "--mix", "ripe_free=1", "--arms", "proxy",
               "--width", "160", "--height", "90", "--out", out, "--no-progress")
    assert code == 0
    text = capsys.readouterr().out
    assert "1 new record(s)" in text and f"agrilogic report {out}" in text
    assert load_campaign(out / LOG_NAME).records[0].trial_id == "t0000-rules"


def test_cli_refuses_bad_options_in_one_line(tmp_path: Path) -> None:
    with pytest.raises(InputError) as exc:
        cli("--perception", "sgg:no-such-model", "--out", tmp_path / "x", "--arms", "proxy")
    assert "agrilogic sgg train" in exc.value.one_line()
    assert not (tmp_path / "x" / LOG_NAME).exists()
    with pytest.raises(InputError, match="--out"):
        cli("--trials", "1")
    with pytest.raises(InputError, match="unknown planner"):
        cli("--planner", "magic", "--out", tmp_path / "y")


def test_tool_tilts_reach_the_trials_gate_and_the_record(tmp_path: Path) -> None:
    """--tool-tilts none: the robot's gate screens the camera-facing orientation only, and the
    record says so (the reference sheet's gate is the same one)."""
    import json

    from agrilogic.eval.campaign.commands import campaign_from_args
    from agrilogic.eval.trial.resources import robot_arms

    parser = argparse.ArgumentParser(prog="agrilogic")
    add_campaign_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["campaign", "--out", str(tmp_path / "c"), "--tool-tilts", "none"])
    assert campaign_from_args(args).trial.tool_tilts_deg == ()
    assert robot_arms(None, "clearing", ()).gate.config.tool_tilts_deg == ()
    assert robot_arms(None).gate.config.tool_tilts_deg == (15.0, 30.0)
    out = tmp_path / "run"
    assert cli("--trials", "1", "--planner", "rules", "--mix", "ripe_free=1", "--width", "160",
               "--height", "90", "--out", out, "--no-progress", "--tool-tilts", "20") == 0
    record = json.loads((out / LOG_NAME).read_text().splitlines()[0])
    assert record["config"]["tool_tilts_deg"] == [20.0]
    assert all("orientation" in a for a in record["execution"]["actions"])


def test_tau_det_under_sgg_is_the_models_operating_point_unless_given(tmp_path: Path) -> None:
    from agrilogic.eval.campaign.commands import campaign_from_args
    from perception.shipped import DEFAULT_MODEL, SHIPPED_DIR, operating_tau_det

    parser = argparse.ArgumentParser(prog="agrilogic")
    add_campaign_parser(parser.add_subparsers(dest="command"))

    def tau(*argv: str) -> float:
        return campaign_from_args(parser.parse_args(["campaign", "--out", str(tmp_path / "c"), *argv])).trial.tau_det

    assert tau() == tau("--perception", "noise:paper_sgdet") == 0.05  # the paper's Table 1
    assert tau("--perception", "sgg") == operating_tau_det(SHIPPED_DIR / DEFAULT_MODEL) != 0.05
    assert tau("--perception", "sgg", "--tau-det", "0.05") == 0.05
