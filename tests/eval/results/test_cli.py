"""agrilogic.eval.results.cli: the ``results`` parser and its defaults (the handler, with a
tiny --quick run: test_commands.py)."""

from __future__ import annotations

import argparse

import pytest

from agrilogic.cli.dispatch import Lazy
from agrilogic.eval.results.cli import add_results_parser


def _parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_results_parser(parser.add_subparsers(dest="command"))
    return parser.parse_args(["results", *argv])


def test_defaults_are_the_full_run() -> None:
    args = _parse()
    assert (args.quick, args.out, args.only, args.trials, args.width, args.height, args.arms, args.jobs,
            args.seed) == (False, None, [], None, 640, 360, "robot", 1, 0)
    assert isinstance(args.func, Lazy) and args.func.name == "cmd_results"


def test_only_repeats(capsys: pytest.CaptureFixture[str]) -> None:
    assert _parse("--only", "a", "--only", "b").only == ["a", "b"]
    with pytest.raises(SystemExit):
        _parse("--arms", "hand")
    assert "invalid choice" in capsys.readouterr().err
