"""``campaign --cart reach|push`` (agrilogic/eval/trial/observe.py): the option reaches the trial's
configuration, the default leaves a run's definition as before, and parking for a push without the
robot's motion gate is one line; through the real command line, a bad value is one line, exit 2."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.campaign.cli import add_campaign_parser
from agrilogic.eval.campaign.commands import campaign_from_args
from agrilogic.eval.trial.spec import TrialConfig


def _trial(tmp_path: Path, *argv: str) -> TrialConfig:
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_campaign_parser(parser.add_subparsers(dest="command"))
    return campaign_from_args(parser.parse_args(["campaign", "--out", str(tmp_path / "c"), *argv])).trial


def test_reach_is_the_default_and_keeps_the_run_definition(tmp_path: Path) -> None:
    trial = _trial(tmp_path)
    assert trial.cart == "reach" and "cart" not in trial.to_json()


def test_push_reaches_the_trial(tmp_path: Path) -> None:
    trial = _trial(tmp_path, "--cart", "push")
    assert trial.cart == "push" and trial.to_json()["cart"] == "push"


def test_push_without_the_robot_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(InputError) as exc:
        _trial(tmp_path, "--cart", "push", "--arms", "proxy")
    assert exc.value.where == "--cart push" and "\n" not in exc.value.one_line()
    assert "--arms robot" in exc.value.one_line()


def test_an_unknown_cart_mode_is_one_line_exit_2(tmp_path: Path) -> None:
    out = subprocess.run([sys.executable, "-m", "agrilogic", "campaign", "--cart", "anywhere", "--out",
                          str(tmp_path / "c")], capture_output=True, text=True, check=False)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "invalid choice: 'anywhere'" in out.stderr and not (tmp_path / "c").exists()
