"""``campaign --loop single|closed --max-pushes N`` (agrilogic/sim/push_loop.py): the option reaches
the trial's configuration, the default leaves a run's definition as before, bad values are one line."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.trial.spec import TrialConfig

TrialFromArgs = Callable[..., TrialConfig]  # the trial_from_args fixture (conftest.py)


def test_single_shot_is_the_default_and_keeps_the_run_definition(trial_from_args: TrialFromArgs) -> None:
    trial = trial_from_args()
    assert trial.loop == "single" and trial.max_pushes == 3
    assert "loop" not in trial.to_json() and "max_pushes" not in trial.to_json()


def test_closed_loop_reaches_the_trial(trial_from_args: TrialFromArgs) -> None:
    trial = trial_from_args("--loop", "closed", "--max-pushes", "2")
    assert (trial.loop, trial.max_pushes) == ("closed", 2)
    assert trial.to_json()["loop"] == "closed" and trial.to_json()["max_pushes"] == 2


@pytest.mark.parametrize(("argv", "where"), [
    (("--loop", "closed", "--perception", "noise:mild"), "--loop closed"),
    (("--loop", "closed", "--arms", "proxy"), "--loop closed"),
    (("--max-pushes", "0"), "--max-pushes"),
    (("--max-pushes", "6"), "--max-pushes"),
])
def test_unusable_loop_options_are_one_line(trial_from_args: TrialFromArgs, argv: tuple[str, ...], where: str) -> None:
    with pytest.raises(InputError) as exc:
        trial_from_args(*argv)
    assert exc.value.where == where and "\n" not in exc.value.one_line()


def test_at_max_pushes_reaches_the_trial_and_its_default_keeps_the_run_definition(
        trial_from_args: TrialFromArgs) -> None:
    trial = trial_from_args("--loop", "closed")
    assert trial.at_max_pushes == "stop" and "at_max_pushes" not in trial.to_json()
    trial = trial_from_args("--loop", "closed", "--at-max-pushes", "approach")
    assert trial.at_max_pushes == "approach" and trial.to_json()["at_max_pushes"] == "approach"


def test_the_closed_loop_ranks_its_pushes_unless_told_otherwise(trial_from_args: TrialFromArgs) -> None:
    """--push-direction not given: ranked under --loop closed, clearing under single (its records and the
    paper-comparison rows as before); a given direction is kept under both."""
    assert trial_from_args().push_direction == "clearing"
    assert trial_from_args("--loop", "closed").push_direction == "ranked"
    assert trial_from_args("--loop", "closed", "--push-direction", "clearing").push_direction == "clearing"
    assert trial_from_args("--push-direction", "ranked").push_direction == "ranked"


def test_at_max_pushes_withdraw_reaches_the_trial(trial_from_args: TrialFromArgs) -> None:
    trial = trial_from_args("--loop", "closed", "--at-max-pushes", "withdraw")
    assert trial.at_max_pushes == "withdraw" and trial.to_json()["at_max_pushes"] == "withdraw"


def test_the_closed_loop_aims_its_approach_unless_told_otherwise(trial_from_args: TrialFromArgs) -> None:
    """--aim not given: access under --loop closed (in the run's definition), none under single (the
    definition as before); --aim access under single is one line."""
    single = trial_from_args()
    assert single.aim == "none" and "aim" not in single.to_json()
    closed = trial_from_args("--loop", "closed")
    assert closed.aim == "access" and closed.to_json()["aim"] == "access"
    off = trial_from_args("--loop", "closed", "--aim", "none")
    assert off.aim == "none" and "aim" not in off.to_json()
    with pytest.raises(InputError) as exc:
        trial_from_args("--aim", "access")
    assert exc.value.where == "--aim access" and "\n" not in exc.value.one_line()


def test_under_the_robots_own_look_the_closed_loop_does_not_aim(trial_from_args: TrialFromArgs) -> None:
    """--perception sgg: the look is the model's, which casts no access rays; --aim defaults to none (the
    run's definition as before --aim) and --aim access is one line."""
    trial = trial_from_args("--loop", "closed", "--perception", "sgg")
    assert trial.aim == "none" and "aim" not in trial.to_json()
    with pytest.raises(InputError) as exc:
        trial_from_args("--loop", "closed", "--perception", "sgg", "--aim", "access")
    assert exc.value.where == "--aim access" and "perception" in exc.value.one_line()
