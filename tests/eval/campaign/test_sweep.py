"""The sensitivity sweep: one campaign per relation-error scale, metrics per scale, a plot."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.campaign.definition import Campaign  # noqa: E402
from agrilogic.eval.campaign.sweep import run_sweep  # noqa: E402
from agrilogic.eval.records.log_writer import LOG_NAME, TrialLog  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig  # noqa: E402

SMALL = TrialConfig(perception="noise:mild", mix="ripe_leaf_occluded=1,ripe_free=1,dense_unripe=1",
                    width=160, height=90, arms="proxy")


def test_sweep_writes_metrics_per_scale_and_a_plot(tmp_path: Path) -> None:
    campaign = Campaign(2, (PlannerSpec("rules"),), SMALL, seed=3)
    result = run_sweep(campaign, "paper_sgdet", [0.0, 2.0], tmp_path, progress=False)
    rows = result["rows"]
    assert [r["scale"] for r in rows] == [0.0, 2.0] and all(r["n"] == 2 for r in rows)
    assert rows[0]["occluded_recall"] >= rows[1]["occluded_recall"]
    assert {"da", "cda", "v_plan", "asr", "ss"} <= set(rows[0])
    assert (tmp_path / "q0" / LOG_NAME).is_file() and (tmp_path / "q2" / LOG_NAME).is_file()
    saved = json.loads((tmp_path / "sweep.json").read_text())
    assert saved["preset"] == "paper_sgdet"
    md = (tmp_path / "sweep.md").read_text()
    assert "| 0 | rules |" in md and "| 2 | rules |" in md
    assert (tmp_path / "sweep.png").read_bytes().startswith(b"\x89PNG")
    q0 = TrialLog(tmp_path / "q0" / LOG_NAME).records()
    assert q0[0]["config"]["perception"] == "noise:paper_sgdet@0"
