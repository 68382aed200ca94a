"""``agrilogic campaign`` on the command line: help texts (the handlers: test_commands.py)."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from agrilogic.eval.campaign.cli import add_campaign_parser


def cli(*argv: str | Path) -> int:
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_campaign_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["campaign", *map(str, argv)])
    return int(args.func(args))


def test_help_texts(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli("--help")
    out = capsys.readouterr().out
    for word in ("--trials", "--planner", "--decoding", "--perception", "--mix", "--jobs", "--executor",
                 "--arms", "--no-execute", "--confidence", "--k-rel", "sweep", "replay", "Exit codes"):
        assert word in out
    with pytest.raises(SystemExit):
        cli("sweep", "--help")
    assert "--scales" in capsys.readouterr().out
