"""``agrilogic report``: the parser (the handler: test_commands.py)."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from agrilogic.eval.report.cli import add_report_parser


def run(*argv: str | Path) -> int:
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_report_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["report", *map(str, argv)])
    return int(args.func(args))


def test_help_documents_the_inputs(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        run("--help")
    out = capsys.readouterr().out
    for word in ("RUN_DIR", "--table", "--out", "--json", "--planner", "trial_id,task_ref", "Exit codes"):
        assert word in out
