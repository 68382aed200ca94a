"""A campaign with a hostile model server goes on: each bad output is a failed attempt, each trial
a logged planning failure, and ``trials.jsonl`` holds every record (real loopback server, real sim)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.campaign.definition import Campaign  # noqa: E402
from agrilogic.eval.campaign.runner import run_campaign  # noqa: E402
from agrilogic.eval.records.log import load_campaign  # noqa: E402
from agrilogic.eval.records.log_writer import LOG_NAME  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig  # noqa: E402

SMALL = TrialConfig(perception="gt", mix="ripe_leaf_occluded=1,ripe_free=1", width=160, height=90,
                    arms="proxy", execute=False)


@pytest.mark.parametrize(("mode", "stage", "problem"), [
    ("content/nan_target.txt", "parse", "NaN is not a JSON number"),
    ("content/deep.txt", "parse", "nested deeper"),
    ("content/huge_id.txt", "parse", "more than 4300 digits"),
    ("midbody", "parse", "closed the connection mid-response"),
    ("trickle", "timeout", "no complete answer within"),
])
def test_a_bad_output_is_a_logged_failure_and_the_campaign_goes_on(
        hostile: str, tmp_path: Path, mode: str, stage: str, problem: str) -> None:
    llm = {"url": f"{hostile}/{mode}/v1", "max_repairs": 1, "timeout_s": 0.5}
    campaign = Campaign(2, (PlannerSpec("rules"), PlannerSpec("llm", "free", llm)), SMALL, seed=3)
    result = run_campaign(campaign, tmp_path, progress=False)
    assert result.written == 4
    lines = (tmp_path / LOG_NAME).read_text().splitlines()
    records = [json.loads(line, parse_constant=lambda c: pytest.fail(f"{c} in the log")) for line in lines]
    llm_records = [r for r in records if r["config"]["label"] == "llm-free"]
    assert len(llm_records) == 2
    for r in llm_records:
        assert r["plan"] is None and r["failure"]["stage"] == stage, r["failure"]
        assert problem in r["failure"]["message"] and len(r["attempts"]) == 2
    assert len(load_campaign(tmp_path / LOG_NAME).records) == 4  # the report can read it
    again = run_campaign(campaign, tmp_path, progress=False)  # a resume does not hit them again
    assert again.written == 0 and again.skipped == 4
