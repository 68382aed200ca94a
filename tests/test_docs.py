"""The docs describe the system as it is (issue #29): Markdown tables are whole, history is in
CHANGELOG.md (no "issue #N" in README.md or docs/), and CHANGELOG.md has its "## Unreleased" section."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _tables(text: str) -> list[tuple[int, list[str]]]:
    """(first line number, lines) of every run of lines starting with '|' outside code fences."""
    out: list[tuple[int, list[str]]] = []
    fenced = False
    run: list[str] = []
    start = 0
    for n, line in enumerate([*text.splitlines(), ""], 1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
        if not fenced and line.lstrip().startswith("|"):
            if not run:
                start = n
            run.append(line.strip())
        elif run:
            out.append((start, run))
            run = []
    return out


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_every_table_has_its_header_and_separator(page: Path) -> None:
    for start, rows in _tables(page.read_text(encoding="utf-8")):
        assert len(rows) >= 2 and re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", rows[1]), (
            f"{page.name}:{start}: a table without its header row and separator (a row split off by a paragraph?)")


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_no_history_in_the_docs(page: Path) -> None:
    lines = page.read_text(encoding="utf-8").splitlines()
    hits = [f"{page.name}:{n}: {line.strip()}" for n, line in enumerate(lines, 1) if re.search(r"\bissues? #\d+", line)]
    assert not hits, "history belongs in CHANGELOG.md:\n" + "\n".join(hits)


def test_the_changelog_has_an_unreleased_section() -> None:
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert "\n## Unreleased\n" in text
