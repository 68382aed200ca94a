"""``agrilogic results`` (agrilogic.eval.results.commands): a tiny --quick run (2 trials, rules only)
and the page generated from it."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from agrilogic.cli import main
from agrilogic.eval.metrics.section4 import compute_all
from agrilogic.eval.records.log import load_campaign
from agrilogic.eval.results.commands import EVAL_JSON
from agrilogic.eval.results.rows import RUNS_NAME

TINY = ("results", "--quick", "--only", "rules-gt", "--trials", "2", "--width", "160", "--height", "90",
        "--arms", "proxy")


@pytest.fixture(scope="module")
def run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("results")
    assert main([*TINY, "--out", str(out)]) == 0
    return out


def _line(page: str, start: str) -> str:
    return next(line for line in page.splitlines() if line.startswith(start))


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split(" | ")]


def test_the_page_is_generated_from_the_run(run: Path) -> None:
    page = (run / "RESULTS.md").read_text()
    log = load_campaign(run / "rules-asp_gt" / "trials.jsonl")
    values = compute_all([t for t in log.records if t.planner == "rules"])
    assert _cells(_line(page, "| V_plan |"))[2] == str(values["v_plan"])
    assert _cells(_line(page, "| DA (full tuple) |"))[2] == str(values["da"])
    runs_line = _line(page, "| rules-gt |")
    assert "| 2 / 2 |" in runs_line and runs_line.rstrip().endswith("| done |")
    assert "agrilogic campaign --trials 2 --planner rules --perception gt" in runs_line
    invocation = json.loads((run / "rules-asp_gt" / RUNS_NAME).read_text().splitlines()[-1])
    assert invocation["commit"] in runs_line and f"{invocation['machine']['cores']} cores" in runs_line
    assert _line(page, "| asp-gt |").rstrip().endswith("| not run in this session |")
    assert _line(page, "| llm-free-sgg |").rstrip().endswith("| not run in this session |")
    assert "**rules-gt** (N = 2)" in page and "Oracle replay: DA logged" in page
    assert str(run) not in page  # no machine paths


def test_the_perception_table_is_read_from_the_shipped_eval(run: Path) -> None:
    page = (run / "RESULTS.md").read_text()
    row = json.loads(EVAL_JSON.read_text())["model"]["sgdet"]["table6_row"]
    assert f"| shipped sim-motifs, sgdet | {row[0]:.1f} | {row[1]:.1f} | {row[2]:.1f} |" in page
    assert "| paper, sgdet | 67.8 | 75.2 | 35.0 | 22.1 | 64.0 | 47.0 |" in page


def test_the_linked_artefacts_exist_and_are_small(run: Path) -> None:
    page = (run / "RESULTS.md").read_text()
    links = re.findall(r"\]\((results/[^)]+)\)", page)
    assert any(link.endswith("report.md") for link in links) and any(link.endswith(".png") for link in links)
    for link in links:
        f = run / link
        assert f.is_file() and f.stat().st_size < 400_000


def test_regenerating_without_running_reflects_the_log(run: Path) -> None:
    before = (run / "rules-asp_gt" / RUNS_NAME).read_text()
    page = run / "again.md"
    assert main([*TINY, "--trials", "3", "--out", str(run), "--page", str(page), "--no-run", "--no-replay"]) == 0
    assert (run / "rules-asp_gt" / RUNS_NAME).read_text() == before  # nothing ran
    assert _line(page.read_text(), "| rules-gt |").rstrip().endswith("| partial (2 of 3) |")


def test_bad_rows_are_one_line_errors(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    assert main(["results", "--only", "nope", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("agrilogic: error: --only") and "\n" not in err
    assert main(["results", "--trials", "0", "--out", str(tmp_path)]) == 2


def test_help_and_list(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["results", "--help"]) == 0
    text = capsys.readouterr().out
    for word in ("--quick", "--only", "--no-run", "RESULTS.md", "Exit codes"):
        assert word in text
    assert main(["results", "--list", "--only", "llm-free-gt"]) == 0
    assert "--decoding free" in capsys.readouterr().out


def test_the_script_is_a_thin_wrapper() -> None:
    import subprocess

    root = Path(__file__).resolve().parents[3]
    out = subprocess.run([str(root / "scripts" / "results.sh"), "--list", "--only", "asp-sgg"], capture_output=True,
                         text=True, timeout=120, check=True).stdout
    assert out.startswith("asp-sgg") and "--planner asp --perception sgg" in out


def test_a_stopped_run_logs_the_invocation_and_resumes(tmp_path: Path) -> None:
    import os
    import signal
    import subprocess
    import sys
    import time

    sixty = [*TINY, "--trials", "60", "--no-replay", "--out", str(tmp_path)]  # the last --trials wins
    argv = [sys.executable, "-m", "agrilogic", *sixty]
    proc = subprocess.Popen(argv, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    log = tmp_path / "rules-asp_gt" / "trials.jsonl"
    deadline = time.time() + 120
    while time.time() < deadline and not (log.is_file() and log.read_text().count("\n") >= 2):
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGTERM)  # how a background (nohup) run is stopped
    proc.wait(timeout=60)
    entry = json.loads((tmp_path / "rules-asp_gt" / RUNS_NAME).read_text().splitlines()[-1])
    assert entry["exit"] != 0 and entry["command"].startswith("agrilogic campaign --trials 60")
    kept = load_campaign(log).records
    assert 2 <= len(kept) < 60
    assert main([*sixty, "--no-run"]) == 0
    line = _line((tmp_path / "RESULTS.md").read_text(), "| rules-gt |")
    assert f"partial ({len(kept)} of 60) (last campaign exit {entry['exit']})" in line


def test_default_paths_are_under_the_current_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import argparse

    from agrilogic.eval.results.commands import _paths

    monkeypatch.chdir(tmp_path)
    full = _paths(argparse.Namespace(out=None, page=None, quick=False))
    assert full == (tmp_path.resolve() / "runs" / "results" / "full", tmp_path.resolve() / "RESULTS.md")
    quick = _paths(argparse.Namespace(out=None, page=None, quick=True))
    assert quick[1] == tmp_path.resolve() / "runs" / "results" / "quick" / "RESULTS.md"


def test_no_run_where_nothing_ran_keeps_the_page(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "RESULTS.md").write_text("measured\n")
    assert main(["results", "--no-run"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "nothing to write" in err, err
    assert (tmp_path / "RESULTS.md").read_text() == "measured\n"
    assert not (tmp_path / "results").exists()
