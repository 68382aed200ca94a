"""`agrilogic campaign` then `agrilogic report`, through the real command line (``agrilogic.cli.main``):
decision-only runs, confidence-aware runs, multi-planner runs and the admitted relations' recall."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.cli import main  # noqa: E402
from agrilogic.eval.metrics.sgg_recall import restrict  # noqa: E402
from agrilogic.eval.records.log_writer import TrialLog  # noqa: E402
from perception.evaluate import evaluate  # noqa: E402
from perception.graph import ground_truth, prediction_from_scene  # noqa: E402

SMALL = ("--arms", "proxy", "--width", "160", "--height", "90", "--no-progress")
GT_RUN = ("--trials", "2", "--planner", "rules", "--mix", "ripe_free=1,ripe_leaf_occluded=1", "--seed", "2", *SMALL)
#: Two planners on imperfect perception, with a band that makes every scored occlusion uncertain.
PAIRED = ("--trials", "3", "--planner", "rules,asp", "--mix", "ripe_leaf_occluded=1,ripe_free=1,dense_unripe=1",
          "--seed", "1", "--perception", "noise:paper_sgdet", "--confidence", "reobserve",
          "-c", "confidence_band=1000", *SMALL)
DECISION_KEYS = ("psr", "fne", "cas", "v_plan", "v_strict", "da", "tpa", "cda", "tsa", "hr", "vf_da_strict",
                 "vf_da_plan")
EXECUTION_KEYS = ("asr", "ss", "uepr", "time_coop", "time_noncoop", "vec_strict", "vec_plan", "ari_strict",
                  "ari_plan", "p_ve_strict", "p_ve_plan")


def campaign(out: Path, *argv: str) -> None:
    assert main(["campaign", *argv, "--out", str(out)]) == 0


def report_json(run: Path, out: Path, *argv: str) -> dict[str, Any]:
    assert main(["report", str(run), "--out", str(out), "--no-plots", *argv]) == 0
    data: dict[str, Any] = json.loads((out / "report.json").read_text(encoding="utf-8"))
    return data


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("campaigns")
    out = {"executed": root / "executed", "screened": root / "screened", "paired": root / "paired"}
    campaign(out["executed"], *GT_RUN)
    campaign(out["screened"], *GT_RUN, "--no-execute")
    campaign(out["paired"], *PAIRED)
    return out


# ---------------------------------------------------------------------------------------------
# 1. --no-execute
# ---------------------------------------------------------------------------------------------
def test_a_decision_only_run_is_reported(runs: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    capsys.readouterr()
    assert main(["report", str(runs["screened"])]) == 0
    out = capsys.readouterr().out
    assert "ASR not measured (--no-execute)" in out and "UEPR not measured (--no-execute)" in out
    folder = runs["screened"] / "report"
    data = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    assert data["not_measured"] == "--no-execute"
    for key in EXECUTION_KEYS:
        metric = data["metrics"][key]
        assert metric["reason"] == "not measured (--no-execute)", key
        assert all(v is None for k, v in metric.items() if k != "reason"), key
    executed = report_json(runs["executed"], runs["executed"] / "rep")
    for key in DECISION_KEYS:  # same seeds, same decisions: only the execution is missing
        assert data["metrics"][key] == executed["metrics"][key], key
    assert executed["metrics"]["asr"]["denominator"] == 2 and executed["not_measured"] is None
    md = (folder / "report.md").read_text(encoding="utf-8")
    assert "| ASR (action success rate) | not measured (--no-execute) |" in md
    assert "| Screened, not executed (--no-execute) |" in md
    html = (folder / "report.html").read_text(encoding="utf-8")
    assert "Execution not measured (--no-execute)" in html and "<td>not measured (--no-execute)</td>" in html
    assert (folder / "fig7.png").read_bytes().startswith(b"\x89PNG")


# ---------------------------------------------------------------------------------------------
# 2. --confidence
# ---------------------------------------------------------------------------------------------
def test_reobserve_is_its_own_logged_and_counted_outcome(runs: dict[str, Path], tmp_path: Path) -> None:
    records = TrialLog(runs["paired"] / "trials.jsonl").records()
    for label in ("rules", "asp"):
        mine = [r for r in records if r["config"]["label"] == label]
        withheld = [r for r in mine if r["confidence"]["outcome"] == "re-observe"]
        assert withheld, "the band of 1000 permille should make some decision rest on an uncertain FACT"
        for r in withheld:
            assert r["plan"] is None and r["failure"] is None and r["confidence"]["candidate_plan"] is not None
            assert r["confidence"]["uncertain_facts"] and not r["execution"]["executed"]
            assert r["execution"]["abort_reason"] is None
        data = report_json(runs["paired"], tmp_path / label, "--planner", label)
        m = data["metrics"]
        assert (m["re_observe"]["numerator"], m["re_observe"]["denominator"]) == (len(withheld), len(mine))
        successes = sum(r["execution"]["success"] for r in mine)
        aborts = sum(r["execution"]["abort_reason"] is not None for r in mine)
        assert m["asr"]["numerator"] == successes and m["aborted"]["numerator"] == aborts
        table11 = {row[0]: row[1] for row in data["tables"]["table11"]["rows"]}
        assert table11["Re-observe: the decision rests on an uncertain FACT (--confidence)"] == str(len(withheld))
        md = (tmp_path / label / "report.md").read_text(encoding="utf-8")
        rate = f"{len(withheld) / len(mine):.2f} ({len(withheld)}/{len(mine)})"
        assert f"| Re-observe (decision rests on an uncertain FACT, --confidence) | {rate} |" in md


def test_confidence_is_off_by_default(runs: dict[str, Path], tmp_path: Path) -> None:
    (record, *_) = TrialLog(runs["executed"] / "trials.jsonl").records()
    assert "confidence" not in record and record["config"]["confidence"] == "off"
    assert "re_observe" not in report_json(runs["executed"], tmp_path)["metrics"]


def test_confidence_options_are_checked_in_one_line(runs: dict[str, Path], tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    capsys.readouterr()
    assert main(["campaign", *GT_RUN, "--confidence", "conservative", "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "conservative planning needs --planner asp" in err
    assert main(["campaign", *GT_RUN, "--confidence", "reobserve", "--out", str(runs["executed"])]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "trial.confidence: was 'off', now 'reobserve'" in err


# ---------------------------------------------------------------------------------------------
# 3. several planners
# ---------------------------------------------------------------------------------------------
def test_a_multi_planner_run_is_reported_per_planner(runs: dict[str, Path], tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    capsys.readouterr()
    assert main(["report", str(runs["paired"])]) == 0
    out = capsys.readouterr().out
    assert "6 trials" in out and "2 planners" in out and "rules (3 trials):" in out and "asp (3 trials):" in out
    folder = runs["paired"] / "report"
    data = json.loads((folder / "report.json").read_text(encoding="utf-8"))
    assert data["planners"] == ["rules", "asp"] and "metrics" not in data  # nothing mixed
    for label in ("rules", "asp"):
        alone = report_json(runs["paired"], tmp_path / label, "--planner", label)
        assert data["by_planner"][label]["metrics"] == alone["metrics"]
        assert alone["n"] == 3
    header = data["comparison"]["header"]
    assert header == ["Metric", "rules", "asp"]
    md = (folder / "report.md").read_text(encoding="utf-8")
    assert "## Planners side by side" in md and "# Planner rules" in md and "# Planner asp" in md
    html = (folder / "report.html").read_text(encoding="utf-8")
    assert html.index('id="planner-rules"') < html.index('id="trial-t0000-rules"') < html.index('id="planner-asp"')


def test_an_unknown_planner_is_one_line_and_exit_2(runs: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    capsys.readouterr()
    assert main(["report", str(runs["paired"]), "--planner", "magic"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "--planner: no planner 'magic'" in err and "(this run has: rules, asp)" in err


def test_resume_still_works_after_reporting(runs: dict[str, Path], capsys: pytest.CaptureFixture[str]) -> None:
    log = runs["paired"] / "trials.jsonl"
    before = log.read_bytes()
    capsys.readouterr()
    campaign(runs["paired"], *PAIRED)
    assert "0 new record(s), 6 already there" in capsys.readouterr().out
    assert log.read_bytes() == before


# ---------------------------------------------------------------------------------------------
# 4. the admitted relations' recall
# ---------------------------------------------------------------------------------------------
def test_recall_bars_for_imperfect_perception(runs: dict[str, Path], tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    out = tmp_path / "rules"
    assert main(["report", str(runs["paired"]), "--planner", "rules", "--out", str(out)]) == 0
    assert (out / "sgg_recall.png").read_bytes().startswith(b"\x89PNG")
    data = json.loads((out / "report.json").read_text(encoding="utf-8"))
    sgg = data["sgg_recall"]
    assert sgg["status"] == "scored" and sgg["scenes"] == 3 and sgg["ks"] == [50, 100]
    records = [r for r in TrialLog(runs["paired"] / "trials.jsonl").records() if r["config"]["label"] == "rules"]
    gts = [ground_truth(restrict(r["scene"]["ground_truth"], r["facts"]["ground_truth"])) for r in records]
    preds = [prediction_from_scene(restrict(r["scene"]["predicted"], r["facts"]["admitted"])) for r in records]
    expected = evaluate(gts, preds, "sgdet").relations.per_predicate[50]
    assert {p["predicate"]: p["recall"]["50"] for p in sgg["per_predicate"]} == expected
    assert any(v is not None and v < 1.0 for v in expected.values())  # the noise model loses relations
    md = (out / "report.md").read_text(encoding="utf-8")
    assert "## Scene-graph relation recall of the admitted FACTs (noise:paper_sgdet)" in md
    assert "| occluded |" in md and "(sgg_recall.png)" in md
    assert "sgg_recall.png" in (out / "report.html").read_text(encoding="utf-8")


def test_ground_truth_perception_says_one_by_construction(runs: dict[str, Path], tmp_path: Path) -> None:
    data = report_json(runs["executed"], tmp_path)
    assert data["sgg_recall"]["status"] == "by_construction"
    md = (tmp_path / "report.md").read_text(encoding="utf-8")
    assert "1.0 by construction" in md and not (tmp_path / "sgg_recall.png").exists()
