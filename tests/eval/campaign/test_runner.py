"""Campaign runs: paired schema-valid records, resume after a kill or with repeated records,
paired planners, workers, planners added later, refused option changes, decision-only runs,
and the report on what a campaign wrote. (The ``serial`` run is tests/eval/campaign/conftest.py's.)"""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.errors import InputError  # noqa: E402
from agrilogic.eval.campaign.definition import Campaign  # noqa: E402
from agrilogic.eval.campaign.runner import run_campaign  # noqa: E402
from agrilogic.eval.records.log import load_campaign, strip_timing  # noqa: E402
from agrilogic.eval.records.log_writer import LOG_NAME, TrialLog, record_key  # noqa: E402
from agrilogic.eval.report.writer import write_report  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig  # noqa: E402

ROOT = Path(__file__).resolve().parents[3]
SMALL = TrialConfig(perception="noise:mild", mix="ripe_leaf_occluded=1,ripe_free=1,dense_unripe=1",
                    width=160, height=90, arms="proxy")
PAIRED = (PlannerSpec("rules"), PlannerSpec("asp"))


def small(trials: int = 3, planners: tuple[PlannerSpec, ...] = PAIRED, **kw: Any) -> Campaign:
    return Campaign(trials, planners, SMALL, seed=kw.pop("seed", 1))


def stripped(path: Path) -> list[dict[str, Any]]:
    return [strip_timing(r) for r in TrialLog(path).records()]


# ---------------------------------------------------------------------------------------------
# The log
# ---------------------------------------------------------------------------------------------
def test_serial_campaign_writes_paired_schema_valid_records(serial: Path) -> None:
    records = TrialLog(serial / LOG_NAME).records()
    assert [r["trial_id"] for r in records] == [f"t{k:04d}-{p}" for k in range(3) for p in ("rules", "asp")]
    log = load_campaign(serial / LOG_NAME)  # schema + consistency, as the report reads it
    assert len(log.records) == 6
    for k in range(3):
        rules, asp = records[2 * k], records[2 * k + 1]
        assert rules["facts"] == asp["facts"] and rules["baseline"] == asp["baseline"]
    cfg = json.loads((serial / "campaign.json").read_text())
    assert cfg["seed"] == 1 and [p["label"] for p in cfg["planners"]] == ["rules", "asp"]
    for label in ("rules", "asp"):
        view = serial / "planners" / label / LOG_NAME
        mine = load_campaign(view)
        assert [t.trial_id for t in mine.records] == [f"t{k:04d}-{label}" for k in range(3)]
        assert (view.parent / mine.raw[0]["scene"]["image"]).is_file()


def test_the_report_renders_a_campaign(serial: Path, tmp_path: Path) -> None:
    log = load_campaign(serial / "planners" / "rules" / LOG_NAME)
    files = write_report(log.records, tmp_path / "report", str(serial), raw=log.raw,
                         run_dir=serial / "planners" / "rules", plots=False)
    html = files.html.read_text()
    assert "t0000-rules" in html and "data:image/png;base64" in html  # the trial's image is inlined
    assert files.report.n == 3


def test_rerun_skips_everything_already_there(serial: Path) -> None:
    before = (serial / LOG_NAME).read_bytes()
    result = run_campaign(small(), serial, progress=False)
    assert result.written == 0 and result.skipped == 6
    assert (serial / LOG_NAME).read_bytes() == before


KILL_SCRIPT = """
import os, sys
os.environ.setdefault("MUJOCO_GL", "egl")
from agrilogic.eval.campaign.definition import Campaign
from agrilogic.eval.campaign.runner import run_campaign
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig
cfg = TrialConfig(perception="noise:mild", mix="ripe_leaf_occluded=1,ripe_free=1,dense_unripe=1",
                  width=160, height=90, arms="proxy")
run_campaign(Campaign(3, (PlannerSpec("rules"), PlannerSpec("asp")), cfg, seed=1), sys.argv[1], progress=False)
"""


def test_killed_campaign_resumes_without_losing_or_repeating(serial: Path, tmp_path: Path) -> None:
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, "-c", KILL_SCRIPT, str(out)], cwd=ROOT,
                            env={**os.environ, "MUJOCO_GL": "egl"})
    log = out / LOG_NAME
    deadline = time.monotonic() + 60
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if log.exists() and log.read_bytes().count(b"\n") >= 2:
                break
            time.sleep(0.05)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    n = log.read_bytes().count(b"\n")
    assert 2 <= n < 6, "the campaign should have been killed part-way"
    with open(log, "ab") as fh:  # as if the kill had landed in the middle of a write
        fh.write(b'{"schema_version": 1, "trial_id": "t0002-ru')
    result = run_campaign(small(), out, progress=False)
    assert result.repaired_bytes > 0 and result.skipped == n and result.written == 6 - n
    keys = [record_key(r) for r in TrialLog(log).records()]
    assert len(keys) == len(set(keys)) == 6
    assert stripped(log) == stripped(serial / LOG_NAME)


def test_resume_resolves_duplicated_records(serial: Path, tmp_path: Path) -> None:
    import shutil

    out = tmp_path / "dup"
    shutil.copytree(serial, out)
    records = TrialLog(out / LOG_NAME).records()
    twin = json.loads(json.dumps(records[1]))
    twin["timing"] = {**twin["timing"], "total_s": 0.0}  # only a wall time differs (resume reads records strictly)
    rival = json.loads(json.dumps(records[2]))
    rival["flags"]["hallucination"] = not rival["flags"]["hallucination"]
    log = TrialLog(out / LOG_NAME)
    log.append(twin)
    log.append(rival)
    result = run_campaign(small(), out, progress=False)
    assert result.written == 0 and result.skipped == 6
    assert result.duplicates.startswith("2 duplicate record(s) of 2 trial(s)")
    assert "1 identical repeat(s) dropped, 1 differing repeat(s) moved to" in result.duplicates
    assert stripped(out / LOG_NAME) == stripped(serial / LOG_NAME)  # the first record of each trial
    assert TrialLog(out / "trials.duplicates.jsonl").records() == [rival]
    assert len(load_campaign(out / LOG_NAME).records) == 6  # the report reads the log again
    assert run_campaign(small(), out, progress=False).duplicates == ""


def test_jobs_give_the_same_records_as_serial(serial: Path, tmp_path: Path) -> None:
    from agrilogic.eval.campaign.executors import LocalExecutor

    out = tmp_path / "jobs"
    run_campaign(small(), out, LocalExecutor(2), progress=False)
    assert stripped(out / LOG_NAME) == stripped(serial / LOG_NAME)


def test_a_planner_can_be_added_later(serial: Path, tmp_path: Path) -> None:
    out = tmp_path / "grow"
    first = run_campaign(small(2, (PlannerSpec("rules"),)), out, progress=False)
    assert first.written == 2 and not first.views
    second = run_campaign(small(3, PAIRED), out, progress=False)
    assert second.skipped == 2 and second.written == 4
    assert stripped(out / LOG_NAME) == stripped(serial / LOG_NAME)


def test_resume_with_other_trial_options_is_refused(serial: Path) -> None:
    with pytest.raises(InputError, match="other options") as exc:
        run_campaign(Campaign(3, PAIRED, SMALL, seed=2), serial, progress=False)
    assert "seed" in exc.value.one_line()


def test_no_execute_stops_after_screening(tmp_path: Path) -> None:
    cfg = TrialConfig(perception="gt", mix="ripe_free=1", width=160, height=90, arms="proxy", execute=False)
    run_campaign(Campaign(1, (PlannerSpec("rules"),), cfg), tmp_path, progress=False)
    (r,) = TrialLog(tmp_path / LOG_NAME).records()
    assert r["execution"]["skipped"] is True and not r["execution"]["executed"]
    assert r["feasibility"]["checked"] and r["plan"] is not None
    (t,) = load_campaign(tmp_path / LOG_NAME).records  # the report reads it: a decision-only trial
    assert t.execution_skipped and not t.executed and t.abort_reason is None


def test_a_run_started_before_an_option_existed_resumes(serial: Path, tmp_path: Path) -> None:
    import shutil

    old = tmp_path / "old"
    shutil.copytree(serial, old)
    config = json.loads((old / "campaign.json").read_text())
    del config["trial"]["confidence"]  # campaign.json as written before --confidence
    (old / "campaign.json").write_text(json.dumps(config))
    result = run_campaign(small(), old, progress=False)
    assert result.written == 0 and result.skipped == 6
    with pytest.raises(InputError, match="trial.confidence: was 'off', now 'reobserve'"):
        run_campaign(Campaign(3, PAIRED, dataclasses.replace(SMALL, confidence="reobserve"), seed=1), old,
                     progress=False)


