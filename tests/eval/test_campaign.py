"""Campaigns: the trial plan, the durable log, resume after a kill, paired planners, the CLI,
the sensitivity sweep, and the report on what a campaign wrote."""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.errors import InputError  # noqa: E402
from agrilogic.eval.campaign import (  # noqa: E402
    LOG_NAME,
    Campaign,
    Progress,
    TrialLog,
    mix_counts,
    plan_trials,
    record_key,
    run_campaign,
    run_sweep,
)
from agrilogic.eval.campaign_cli import add_campaign_parser  # noqa: E402
from agrilogic.eval.campaign_log import load_campaign  # noqa: E402
from agrilogic.eval.report import write_report  # noqa: E402
from agrilogic.eval.trial_spec import PlannerSpec, TrialConfig, strip_timing  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
SMALL = TrialConfig(perception="noise:mild", mix="ripe_leaf_occluded=1,ripe_free=1,dense_unripe=1",
                    width=160, height=90, arms="proxy")
PAIRED = (PlannerSpec("rules"), PlannerSpec("asp"))


def small(trials: int = 3, planners: tuple[PlannerSpec, ...] = PAIRED, **kw: Any) -> Campaign:
    return Campaign(trials, planners, SMALL, seed=kw.pop("seed", 1))


def stripped(path: Path) -> list[dict[str, Any]]:
    return [strip_timing(r) for r in TrialLog(path).records()]


@pytest.fixture(scope="module")
def serial(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("serial")
    result = run_campaign(small(), out, progress=False)
    assert result.written == 6 and result.skipped == 0
    return out


# ---------------------------------------------------------------------------------------------
# The trial plan
# ---------------------------------------------------------------------------------------------
def test_paper_mix_is_the_papers_distribution() -> None:
    specs = plan_trials(None, "paper", 0)
    assert len(specs) == 50
    counts = Counter(s.scenario for s in specs)
    harvest = counts["ripe_free"] + counts["ripe_leaf_occluded"] + counts["ripe_stem_occluded"]
    prune = counts["heavy_foliage"] + counts["heavy_foliage_occluded"]
    thin = counts["dense_unripe"] + counts["dense_unripe_occluded"]
    coop = counts["ripe_leaf_occluded"] + counts["heavy_foliage_occluded"] + counts["dense_unripe_occluded"]
    assert (harvest, prune, thin, coop) == (11, 14, 25, 14)
    assert [s.pair_id for s in specs[:2]] == ["t0000", "t0001"] and specs[3].seed == 3
    assert plan_trials(None, "paper", 0) == specs  # deterministic
    assert plan_trials(None, "paper", 1) != specs
    longer = plan_trials(120, "paper", 0)
    assert len(longer) == 120 and longer[:50] == specs and plan_trials(120, "paper", 0)[51].seed == 51


def test_mix_option_forms() -> None:
    assert mix_counts("paper") == "paper"
    assert mix_counts("ripe_free=2, dense_unripe:3") == {"ripe_free": 2, "dense_unripe": 3}
    for bad in ("ripe_free", "ripe_free=x", ""):
        with pytest.raises(InputError):
            mix_counts(bad)
    with pytest.raises(InputError, match="unknown scenario"):
        plan_trials(None, "nope=3", 0)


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


def test_torn_last_line_is_repaired(tmp_path: Path) -> None:
    log = TrialLog(tmp_path / LOG_NAME)
    log.append({"trial_id": "a", "config": {"pair": "t0000", "label": "rules"}})
    log.append({"trial_id": "b", "config": {"pair": "t0001", "label": "rules"}})
    with open(log.path, "ab") as fh:
        fh.write(b'{"trial_id": "c", "conf')
    assert log.repair() == len(b'{"trial_id": "c", "conf')
    assert log.keys() == {("t0000", "rules"), ("t0001", "rules")}
    assert log.path.read_bytes().endswith(b"}\n") and log.repair() == 0
    with open(log.path, "ab") as fh:  # a damaged complete last line is dropped too
        fh.write(b"{not json}\n")
    log.repair()
    assert len(log.records()) == 2
    text = log.path.read_text()
    log.path.write_text("{broken\n" + text)  # damage in the middle is not silently dropped
    with pytest.raises(InputError, match=":1"):
        log.repair()


KILL_SCRIPT = """
import os, sys
os.environ.setdefault("MUJOCO_GL", "egl")
from agrilogic.eval.campaign import Campaign, run_campaign
from agrilogic.eval.trial_spec import PlannerSpec, TrialConfig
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
    twin["timing"] = {"total_ms": 0.0}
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
    from agrilogic.eval.executors import LocalExecutor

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


def test_progress_without_tqdm_prints_running_metrics(monkeypatch: pytest.MonkeyPatch, serial: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    import builtins

    real = builtins.__import__

    def no_tqdm(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "tqdm":
            raise ImportError("no tqdm")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_tqdm)
    bar = Progress(6, 0, stream=sys.stdout)
    bar.update(TrialLog(serial / LOG_NAME).records()[:2])
    bar.close()
    out = capsys.readouterr().out
    assert "[2/6]" in out and "rules DA" in out and "asp DA" in out and "ASR" in out


# ---------------------------------------------------------------------------------------------
# The command line
# ---------------------------------------------------------------------------------------------
def cli(*argv: str | Path) -> int:
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_campaign_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["campaign", *map(str, argv)])
    return int(args.func(args))


def test_help_texts(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        cli("--help")
    out = capsys.readouterr().out
    for word in ("--trials", "--planner", "--decoding", "--perception", "--mix", "--jobs", "--executor",
                 "--arms", "--no-execute", "--confidence", "--k-rel", "sweep", "replay", "Exit codes"):
        assert word in out
    with pytest.raises(SystemExit):
        cli("sweep", "--help")
    assert "--scales" in capsys.readouterr().out


def test_cli_runs_and_reports(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cli"
    code = cli("--trials", "1", "--planner", "rules", "--mix", "ripe_free=1", "--arms", "proxy",
               "--width", "160", "--height", "90", "--out", out, "--no-progress")
    assert code == 0
    text = capsys.readouterr().out
    assert "1 new record(s)" in text and f"agrilogic report {out}" in text
    assert load_campaign(out / LOG_NAME).records[0].trial_id == "t0000-rules"


def test_cli_refuses_bad_options_in_one_line(tmp_path: Path) -> None:
    with pytest.raises(InputError) as exc:
        cli("--perception", "sgg:no-such-model", "--out", tmp_path / "x", "--arms", "proxy")
    assert "agrilogic sgg train" in exc.value.one_line()
    assert not (tmp_path / "x" / LOG_NAME).exists()
    with pytest.raises(InputError, match="--out"):
        cli("--trials", "1")
    with pytest.raises(InputError, match="unknown planner"):
        cli("--planner", "magic", "--out", tmp_path / "y")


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


# ---------------------------------------------------------------------------------------------
# The sensitivity sweep
# ---------------------------------------------------------------------------------------------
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
