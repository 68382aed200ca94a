"""The oracle replay: re-planned on ground-truth FACTs the decision recovers cooperation, and on the
admitted FACTs it reproduces the log (also the re-observe decisions of a confidence run)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.campaign.definition import Campaign  # noqa: E402
from agrilogic.eval.campaign.runner import run_campaign  # noqa: E402
from agrilogic.eval.records.log_writer import LOG_NAME, TrialLog  # noqa: E402
from agrilogic.eval.replay.oracle import oracle_replay  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig  # noqa: E402


def records(run: Path, label: str) -> list[dict[str, Any]]:
    """The planner's two records: the leaf-occluded trial first, then the free one."""
    mine = [r for r in TrialLog(run / LOG_NAME).records() if r["config"]["label"] == label]
    return sorted(mine, key=lambda r: r["config"]["scenario"] != "ripe_leaf_occluded")


def test_oracle_replay_recovers_cooperation_and_reproduces_the_log(run: Path) -> None:
    rows = oracle_replay(records(run, "rules"))
    assert all(r.reproduced for r in rows)  # re-planning the admitted FACTs gives the logged decision
    assert [r.logged_agrees["cooperation"] for r in rows] == [False, False]
    assert [r.oracle_agrees["cooperation"] for r in rows] == [True, True]


def test_a_confidence_run_replays_its_reobserve_decisions(tmp_path: Path) -> None:
    cfg = TrialConfig(perception="noise:paper_sgdet", mix="ripe_leaf_occluded=1,ripe_free=1,dense_unripe=1",
                      width=160, height=90, arms="proxy", confidence="reobserve",
                      constants=("confidence_band=1000",))
    run_campaign(Campaign(3, (PlannerSpec("rules"), PlannerSpec("asp")), cfg, seed=1), tmp_path, progress=False)
    logged = TrialLog(tmp_path / LOG_NAME).records()
    assert any(r["confidence"]["outcome"] == "re-observe" for r in logged)
    rows = oracle_replay(logged)
    assert rows and all(row.reproduced for row in rows)  # the replay withholds the same plans
