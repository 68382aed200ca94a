"""``campaign --second-view`` and ``--loop closed --perception sgg``: the options reach the trial's
configuration; unusable combinations are one line (agrilogic/eval/campaign/commands.py)."""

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


def test_the_closed_loop_runs_under_the_scene_graph_model(tmp_path: Path) -> None:
    trial = _trial(tmp_path, "--loop", "closed", "--perception", "sgg")
    assert trial.loop == "closed" and trial.perception == "sgg"


def test_second_view_reaches_the_trial_and_is_off_by_default(tmp_path: Path) -> None:
    assert _trial(tmp_path).second_view is False and "second_view" not in _trial(tmp_path).to_json()
    trial = _trial(tmp_path, "--perception", "sgg", "--confidence", "reobserve", "--second-view")
    assert trial.second_view is True and trial.to_json()["second_view"] is True


@pytest.mark.parametrize("argv", [
    ("--perception", "sgg", "--second-view"),  # no --confidence: nothing is ever withheld
    ("--confidence", "reobserve", "--second-view"),  # ground truth is never uncertain
])
def test_unusable_second_view_options_are_one_line(tmp_path: Path, argv: tuple[str, ...]) -> None:
    with pytest.raises(InputError) as exc:
        _trial(tmp_path, *argv)
    assert exc.value.where == "--second-view" and "\n" not in exc.value.one_line()


def test_second_view_always_needs_no_confidence_and_is_written_only_when_given(tmp_path: Path) -> None:
    trial = _trial(tmp_path, "--perception", "sgg", "--second-view", "always")
    assert trial.second_view is True and trial.second_view_when == "always"
    assert trial.to_json()["second_view_when"] == "always"
    withheld = _trial(tmp_path, "--perception", "sgg", "--confidence", "reobserve", "--second-view")
    assert withheld.second_view_when == "withheld" and "second_view_when" not in withheld.to_json()


def test_second_view_choices_are_the_trials() -> None:
    from agrilogic.eval.campaign.cli import SECOND_VIEW_WHEN
    from agrilogic.eval.trial.second_view import WHEN
    assert SECOND_VIEW_WHEN == WHEN


def test_second_view_always_under_ground_truth_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(InputError) as exc:
        _trial(tmp_path, "--second-view", "always")
    assert exc.value.where == "--second-view" and "sgg" in exc.value.one_line()
