"""The campaign every test of this folder reads: 3 small trials x (rules, asp), run serially once
per session (``serial``), so the runner's and the progress line's tests share one run."""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from agrilogic.eval.campaign.definition import Campaign  # noqa: E402
from agrilogic.eval.campaign.runner import run_campaign  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig  # noqa: E402

#: ``campaign --out TMP/c ARGV...`` parsed as the command line parses it, to the trial configuration
TrialFromArgs = Callable[..., TrialConfig]


@pytest.fixture
def trial_from_args(tmp_path: Path) -> TrialFromArgs:
    """The trial configuration ``agrilogic campaign ARGV`` would run (agrilogic/eval/campaign/commands.py)."""
    from agrilogic.eval.campaign.cli import add_campaign_parser
    from agrilogic.eval.campaign.commands import campaign_from_args

    def parse(*argv: str) -> TrialConfig:
        parser = argparse.ArgumentParser(prog="agrilogic")
        add_campaign_parser(parser.add_subparsers(dest="command"))
        return campaign_from_args(parser.parse_args(["campaign", "--out", str(tmp_path / "c"), *argv])).trial

    return parse


SMALL = TrialConfig(perception="noise:mild", mix="ripe_leaf_occluded=1,ripe_free=1,dense_unripe=1",
                    width=160, height=90, arms="proxy")
PAIRED = (PlannerSpec("rules"), PlannerSpec("asp"))


@pytest.fixture(scope="session")
def serial(tmp_path_factory: pytest.TempPathFactory) -> Path:
    pytest.importorskip("mujoco")
    out = tmp_path_factory.mktemp("serial")
    result = run_campaign(Campaign(3, PAIRED, SMALL, seed=1), out, progress=False)
    assert result.written == 6 and result.skipped == 0
    return out
