"""``campaign --cart reach|push`` (agrilogic/eval/trial/observe.py): the option reaches the trial's
configuration, the default leaves a run's definition as before, and parking for a push without the
robot's motion gate is one line; through the real command line, a bad value is one line, exit 2."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.trial.spec import TrialConfig

TrialFromArgs = Callable[..., TrialConfig]  # the trial_from_args fixture (conftest.py)


def test_reach_is_the_default_and_keeps_the_run_definition(trial_from_args: TrialFromArgs) -> None:
    trial = trial_from_args()
    assert trial.cart == "reach" and "cart" not in trial.to_json()


def test_push_reaches_the_trial(trial_from_args: TrialFromArgs) -> None:
    trial = trial_from_args("--cart", "push")
    assert trial.cart == "push" and trial.to_json()["cart"] == "push"


def test_push_without_the_robot_is_one_line(trial_from_args: TrialFromArgs) -> None:
    with pytest.raises(InputError) as exc:
        trial_from_args("--cart", "push", "--arms", "proxy")
    assert exc.value.where == "--cart push" and "\n" not in exc.value.one_line()
    assert "--arms robot" in exc.value.one_line()


def test_an_unknown_cart_mode_is_one_line_exit_2(tmp_path: Path) -> None:
    out = subprocess.run([sys.executable, "-m", "agrilogic", "campaign", "--cart", "anywhere", "--out",
                          str(tmp_path / "c")], capture_output=True, text=True, check=False)
    assert out.returncode == 2 and "Traceback" not in out.stderr
    assert "invalid choice: 'anywhere'" in out.stderr and not (tmp_path / "c").exists()
