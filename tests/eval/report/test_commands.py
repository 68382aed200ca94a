"""``agrilogic report`` (agrilogic.eval.report.commands): the two inputs, --json, and one-line errors for bad input."""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.report.cli import add_report_parser

ROOT = Path(__file__).resolve().parents[3]
FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


def run(*argv: str | Path) -> int:
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_report_parser(parser.add_subparsers(dest="command"))
    args = parser.parse_args(["report", *map(str, argv)])
    return int(args.func(args))


def test_table_reproduces_the_paper(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run("--table", ROOT / "examples" / "trials_paper.csv", "--out", tmp_path, "--no-plots") == 0
    out = capsys.readouterr().out
    assert "50 trials" in out and "PSR 0.90 (45/50)" in out and "UEPR 1.00 (12/12)" in out
    assert "VF-DA 0.64 (25/39) over V_strict, 0.61 (25/41) over V_plan" in out
    assert "task strata (Table 8):" in out and "attribution (Table 9): 9 cooperation flips" in out
    assert "paper's reading 1.00 (12/12)" in out
    assert (tmp_path / "report.md").is_file() and (tmp_path / "report.html").is_file()


def test_json_on_stdout(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run("--table", FIXTURES / "good.csv", "--out", tmp_path, "--json", "--no-plots") == 0
    data = json.loads(capsys.readouterr().out)
    assert data["n"] == 4 and data["metrics"]["psr"]["numerator"] == 3


def test_run_directory_and_default_output(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run_dir = tmp_path / "run"
    shutil.copytree(FIXTURES / "run", run_dir)
    assert run(run_dir, "--no-plots") == 0
    assert "3 trials" in capsys.readouterr().out
    page = (run_dir / "report" / "report.html").read_text(encoding="utf-8")
    assert 'id="trial-t2"' in page


def test_table_default_output_is_in_the_current_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    (tmp_path / "data").mkdir()
    table = tmp_path / "data" / "field.csv"
    shutil.copy(FIXTURES / "good.csv", table)
    monkeypatch.chdir(tmp_path)
    assert run("--table", table, "--no-plots") == 0
    assert (tmp_path / "field-report" / "report.md").is_file()
    assert [p.name for p in (tmp_path / "data").iterdir()] == ["field.csv"]  # nothing beside the table


@pytest.mark.parametrize("argv, says", [
    ((), "give RUN_DIR or --table"),
    (("somewhere", "--table", "x.csv"), "not both"),
    (("/nonexistent/run",), "no such run directory"),
    (("--table", FIXTURES / "broken" / "bad_bool.csv"), "bad_bool.csv:3:psr: expected a boolean"),
])
def test_bad_input_raises_one_line_errors(argv: tuple[str, ...], says: str) -> None:
    with pytest.raises(InputError) as info:
        run(*argv)
    assert says in info.value.one_line()


def test_a_folder_without_trials_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="not a run directory"):
        run(tmp_path)


def test_a_table_with_a_planner_column_is_split(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    lines = (FIXTURES / "good.csv").read_text(encoding="utf-8").splitlines()
    labels = ["planner", "rules", "asp", "rules", "asp"]
    table = tmp_path / "two.csv"
    table.write_text("\n".join(f"{line},{lab}" for line, lab in zip(lines, labels, strict=True)) + "\n",
                     encoding="utf-8")
    assert run("--table", table, "--no-plots") == 0
    out = capsys.readouterr().out
    assert "2 planners" in out and "rules (2 trials)" in out and "asp (2 trials)" in out
    assert run("--table", table, "--planner", "asp", "--no-plots") == 0
    assert "2 trials from" in capsys.readouterr().out
    assert (tmp_path / "two-report" / "asp" / "report.md").is_file()  # default --out for one planner


def test_planner_on_a_table_without_labels_is_refused() -> None:
    with pytest.raises(InputError, match="--planner: no planner 'rules' in .*good.csv .its trials name no planner"):
        run("--table", FIXTURES / "good.csv", "--planner", "rules", "--no-plots")


def test_a_log_label_reaches_the_terminal_escaped(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A planner label is text from the log: an escape sequence in it is printed as \\x1b, never sent raw."""
    log = tmp_path / "run" / "trials.jsonl"
    log.parent.mkdir()
    raws = [json.loads(line) for line in (FIXTURES / "run" / "trials.jsonl").read_text().splitlines()]
    for r, label in zip(raws, ["a\x1b]0;pwned\x07", "b\x1b[2J", "b\x1b[2J"], strict=True):
        r["config"]["label"] = label
    log.write_text("".join(json.dumps(r) + "\n" for r in raws))
    assert run(log.parent, "--no-plots") == 0
    out = capsys.readouterr().out
    assert "\x1b" not in out and "\x07" not in out
    assert "a\\x1b]0;pwned\\x07" in out and "b\\x1b[2J" in out
