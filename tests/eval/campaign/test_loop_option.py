"""``campaign --loop single|closed --max-pushes N`` (agrilogic/sim/push_loop.py): the option reaches
the trial's configuration, the default leaves a run's definition as before, bad values are one line."""

from __future__ import annotations

import argparse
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


def test_single_shot_is_the_default_and_keeps_the_run_definition(tmp_path: Path) -> None:
    trial = _trial(tmp_path)
    assert trial.loop == "single" and trial.max_pushes == 3
    assert "loop" not in trial.to_json() and "max_pushes" not in trial.to_json()


def test_closed_loop_reaches_the_trial(tmp_path: Path) -> None:
    trial = _trial(tmp_path, "--loop", "closed", "--max-pushes", "2")
    assert (trial.loop, trial.max_pushes) == ("closed", 2)
    assert trial.to_json()["loop"] == "closed" and trial.to_json()["max_pushes"] == 2


@pytest.mark.parametrize(("argv", "where"), [
    (("--loop", "closed", "--perception", "noise:mild"), "--loop closed"),
    (("--loop", "closed", "--arms", "proxy"), "--loop closed"),
    (("--max-pushes", "0"), "--max-pushes"),
    (("--max-pushes", "6"), "--max-pushes"),
])
def test_unusable_loop_options_are_one_line(tmp_path: Path, argv: tuple[str, ...], where: str) -> None:
    with pytest.raises(InputError) as exc:
        _trial(tmp_path, *argv)
    assert exc.value.where == where and "\n" not in exc.value.one_line()


def test_at_max_pushes_reaches_the_trial_and_its_default_keeps_the_run_definition(tmp_path: Path) -> None:
    trial = _trial(tmp_path, "--loop", "closed")
    assert trial.at_max_pushes == "stop" and "at_max_pushes" not in trial.to_json()
    trial = _trial(tmp_path, "--loop", "closed", "--at-max-pushes", "approach")
    assert trial.at_max_pushes == "approach" and trial.to_json()["at_max_pushes"] == "approach"


def test_the_closed_loop_ranks_its_pushes_unless_told_otherwise(tmp_path: Path) -> None:
    """--push-direction not given: ranked under --loop closed, clearing under single (its records and the
    paper-comparison rows as before); a given direction is kept under both."""
    assert _trial(tmp_path).push_direction == "clearing"
    assert _trial(tmp_path, "--loop", "closed").push_direction == "ranked"
    assert _trial(tmp_path, "--loop", "closed", "--push-direction", "clearing").push_direction == "clearing"
    assert _trial(tmp_path, "--push-direction", "ranked").push_direction == "ranked"


def test_at_max_pushes_withdraw_reaches_the_trial(tmp_path: Path) -> None:
    trial = _trial(tmp_path, "--loop", "closed", "--at-max-pushes", "withdraw")
    assert trial.at_max_pushes == "withdraw" and trial.to_json()["at_max_pushes"] == "withdraw"


def test_the_closed_loop_aims_its_approach_unless_told_otherwise(tmp_path: Path) -> None:
    """--aim not given: access under --loop closed (in the run's definition), none under single (the
    definition as before); --aim access under single is one line."""
    single = _trial(tmp_path)
    assert single.aim == "none" and "aim" not in single.to_json()
    closed = _trial(tmp_path, "--loop", "closed")
    assert closed.aim == "access" and closed.to_json()["aim"] == "access"
    off = _trial(tmp_path, "--loop", "closed", "--aim", "none")
    assert off.aim == "none" and "aim" not in off.to_json()
    with pytest.raises(InputError) as exc:
        _trial(tmp_path, "--aim", "access")
    assert exc.value.where == "--aim access" and "\n" not in exc.value.one_line()


def test_under_the_robots_own_look_the_closed_loop_does_not_aim(tmp_path: Path) -> None:
    """--perception sgg: the look is the model's, which casts no access rays; --aim defaults to none (the
    run's definition as before --aim) and --aim access is one line."""
    trial = _trial(tmp_path, "--loop", "closed", "--perception", "sgg")
    assert trial.aim == "none" and "aim" not in trial.to_json()
    with pytest.raises(InputError) as exc:
        _trial(tmp_path, "--loop", "closed", "--perception", "sgg", "--aim", "access")
    assert exc.value.where == "--aim access" and "perception" in exc.value.one_line()
