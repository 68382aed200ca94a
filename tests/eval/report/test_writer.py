"""write_report: Markdown, JSON, PNGs and HTML, written atomically into the output folder."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.eval.records.table import load_table
from agrilogic.eval.report.tables import Table
from agrilogic.eval.report.writer import table_markdown, write_report

ROOT = Path(__file__).resolve().parents[3]
TRIALS = load_table(ROOT / "examples" / "trials_paper.csv")


def test_writes_markdown_json_pngs_and_html(tmp_path: Path) -> None:
    pytest.importorskip("matplotlib")
    files = write_report(TRIALS, tmp_path / "out", "examples/trials_paper.csv")
    assert files.plots_skipped is None
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == [
        "fig7.png", "fig9.png", "report.html", "report.json", "report.md", "trials.png"]
    md = files.markdown.read_text(encoding="utf-8")
    assert "| PSR (precondition satisfaction rate) | 0.90 (45/50) |" in md
    assert "![" in md and "(fig7.png)" in md
    assert "Reproduced 81 of 82 published numbers" in md
    for png in files.plots:
        assert png.read_bytes().startswith(b"\x89PNG")
    html = files.html.read_text(encoding="utf-8")
    assert html.count("data:image/png;base64,") == 3
    data = json.loads(files.json.read_text(encoding="utf-8"))
    assert data["report_version"] == 2 and data["n"] == 50
    assert data["metrics"]["vf_da_plan"] == {"numerator": 25, "denominator": 41, "rate": 25 / 41}
    assert data["attribution"]["fisher"]["table"] == [[2, 6], [7, 35]]
    assert not [name for name in (tmp_path / "out").iterdir() if name.name.startswith(".")]  # no temp files left


def test_without_plots(tmp_path: Path) -> None:
    files = write_report(TRIALS[:5], tmp_path, "five", plots=False)
    assert files.plots == () and files.plots_skipped == "plots not requested"
    assert "![" not in files.markdown.read_text(encoding="utf-8")


def test_unwritable_output_is_an_input_error(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("x", encoding="utf-8")
    with pytest.raises(InputError, match="cannot create the report folder"):
        write_report(TRIALS, blocker / "sub", "x", plots=False)


def test_write_atomic_replaces_and_is_readable(tmp_path: Path) -> None:
    target = tmp_path / "a.txt"
    write_atomic(target, b"one")
    write_atomic(target, b"two")
    assert target.read_bytes() == b"two" and target.stat().st_mode & 0o444 == 0o444
    assert [p.name for p in tmp_path.iterdir()] == ["a.txt"]


def test_markdown_escapes_pipes() -> None:
    out = table_markdown(Table("k", "T", ("a|b",), (("x|y",),), "note"))
    assert "| a\\|b |" in out and "| x\\|y |" in out and out.rstrip().endswith("note")
