"""One campaign at a time per run directory (agrilogic/eval/campaign/run_lock.py)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from agrilogic.errors import InputError  # noqa: E402
from agrilogic.eval.campaign.definition import Campaign  # noqa: E402
from agrilogic.eval.campaign.run_lock import run_lock  # noqa: E402
from agrilogic.eval.campaign.runner import run_campaign  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig  # noqa: E402


def test_a_second_holder_is_refused_and_the_lock_is_released(tmp_path: Path) -> None:
    with run_lock(tmp_path), pytest.raises(InputError, match="another campaign is writing this run directory"), \
            run_lock(tmp_path):
        pass
    with run_lock(tmp_path):  # released at the end of the block
        pass
    assert list(tmp_path.iterdir()) == []  # no lock file left behind


def test_a_second_campaign_on_the_same_out_is_refused(tmp_path: Path) -> None:
    pytest.importorskip("mujoco")
    c = Campaign(1, (PlannerSpec("rules"),), TrialConfig(perception="noise:mild", mix="ripe_free=1", width=160,
                                                          height=90, arms="proxy"), seed=1)
    # as if another campaign process were writing it
    with run_lock(tmp_path), pytest.raises(InputError, match="another campaign is writing"):
        run_campaign(c, tmp_path, progress=False)
    assert not (tmp_path / "trials.jsonl").exists()
    run_campaign(c, tmp_path, progress=False, limit=0)  # free again


def test_a_missing_folder_is_one_line(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="cannot open the run directory"), run_lock(tmp_path / "nope"):
        pass
