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
