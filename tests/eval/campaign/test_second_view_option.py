"""``campaign --second-view`` and ``--loop closed --perception sgg``: the options reach the trial's
configuration; unusable combinations are one line (agrilogic/eval/campaign/commands.py)."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.trial.spec import TrialConfig

TrialFromArgs = Callable[..., TrialConfig]  # the trial_from_args fixture (conftest.py)


def test_the_closed_loop_runs_under_the_scene_graph_model(trial_from_args: TrialFromArgs) -> None:
    trial = trial_from_args("--loop", "closed", "--perception", "sgg")
    assert trial.loop == "closed" and trial.perception == "sgg"


def test_second_view_reaches_the_trial_and_is_off_by_default(trial_from_args: TrialFromArgs) -> None:
    assert trial_from_args().second_view is False and "second_view" not in trial_from_args().to_json()
    trial = trial_from_args("--perception", "sgg", "--confidence", "reobserve", "--second-view")
    assert trial.second_view is True and trial.to_json()["second_view"] is True


@pytest.mark.parametrize("argv", [
    ("--perception", "sgg", "--second-view"),  # no --confidence: nothing is ever withheld
    ("--confidence", "reobserve", "--second-view"),  # ground truth is never uncertain
])
def test_unusable_second_view_options_are_one_line(trial_from_args: TrialFromArgs, argv: tuple[str, ...]) -> None:
    with pytest.raises(InputError) as exc:
        trial_from_args(*argv)
    assert exc.value.where == "--second-view" and "\n" not in exc.value.one_line()


def test_second_view_always_needs_no_confidence_and_is_written_only_when_given(trial_from_args: TrialFromArgs) -> None:
    trial = trial_from_args("--perception", "sgg", "--second-view", "always")
    assert trial.second_view is True and trial.second_view_when == "always"
    assert trial.to_json()["second_view_when"] == "always"
    withheld = trial_from_args("--perception", "sgg", "--confidence", "reobserve", "--second-view")
    assert withheld.second_view_when == "withheld" and "second_view_when" not in withheld.to_json()


def test_second_view_choices_are_the_trials() -> None:
    from agrilogic.eval.campaign.cli import SECOND_VIEW_WHEN
    from agrilogic.eval.trial.second_view import WHEN
    assert SECOND_VIEW_WHEN == WHEN


def test_second_view_always_under_ground_truth_is_one_line(trial_from_args: TrialFromArgs) -> None:
    with pytest.raises(InputError) as exc:
        trial_from_args("--second-view", "always")
    assert exc.value.where == "--second-view" and "sgg" in exc.value.one_line()
