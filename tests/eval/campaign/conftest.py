"""The campaign every test of this folder reads: 3 small trials x (rules, asp), run serially once
per session (``serial``), so the runner's and the progress line's tests share one run."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from agrilogic.eval.campaign.definition import Campaign  # noqa: E402
from agrilogic.eval.campaign.runner import run_campaign  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig  # noqa: E402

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
