"""The report of a multi-planner run: a side-by-side table, then one full section per planner.

Each planner's trials are reported alone (every metric, table and plot of
:mod:`agrilogic.eval.report.writer`, computed over that planner's trials only); nothing is mixed.
Files: ``report.md`` and ``report.html`` (the comparison table, then a section per planner),
``report.json`` (``planners``, ``comparison``, and each planner's single-report JSON under
``by_planner``) and the PNGs with the planner label in front (``rules-fig7.png`` ...).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from html import escape
from pathlib import Path

from agrilogic import jsonio
from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.eval.metrics import section4 as metrics
from agrilogic.eval.records.labels import file_label
from agrilogic.eval.report.header import settings_markdown, summary_markdown
from agrilogic.eval.report.html import intro, page, plots_html, table_html, trials_html
from agrilogic.eval.report.planner_split import PlannerGroup
from agrilogic.eval.report.tables import Report, Table, build_report
from agrilogic.eval.report.writer import (
    REPORT_VERSION,
    draw,
    intro_markdown,
    make_dir,
    plots_markdown,
    report_tables,
    table_json,
    table_markdown,
    to_json,
)

#: The comparison table's rows, in the order of Tables 5 and 13.
COMPARED: tuple[str, ...] = (*(k for k, _, _ in metrics.SIMPLE), "re_observe", "time_coop", "time_noncoop",
                             *(f"{stem}_{v}" for stem, _, _ in metrics.VALIDITY_AWARE for v in metrics.VALIDITIES))


@dataclass(frozen=True)
class PlannerSection:
    """One planner's report, its tables and its plot files."""

    label: str
    report: Report
    tables: tuple[Table, ...]
    plots: tuple[str, ...]


@dataclass(frozen=True)
class MultiReportFiles:
    """What :func:`write_multi_report` wrote."""

    sections: tuple[PlannerSection, ...]
    comparison: Table
    markdown: Path
    json: Path
    html: Path
    plots: tuple[Path, ...]
    plots_skipped: str | None


def comparison_table(sections: Sequence[PlannerSection]) -> Table:
    """Every single-number metric, one column per planner (each over that planner's trials only)."""
    names = metrics.labels()
    rows = [("N (trials)", *(str(s.report.n) for s in sections))]
    for key in COMPARED:
        if any(key in s.report.values for s in sections):
            rows.append((names[key], *(str(s.report.values.get(key, "–")) for s in sections)))
    return Table("planners", "Planners side by side", ("Metric", *(s.label for s in sections)), tuple(rows),
                 "Each column is computed over that planner's trials alone; the sections below hold every "
                 "table per planner. One planner: agrilogic report RUN_DIR --planner LABEL.")


def _section_markdown(s: PlannerSection) -> str:
    parts = [f"# Planner {s.label}", "", *summary_markdown(s.report), *intro_markdown(s.report)]
    parts += [table_markdown(_titled(t, s.label)) for t in s.tables]
    if s.plots:
        parts += [f"## {s.label}: plots\n", *plots_markdown(s.plots)]
    return "\n".join(parts)


def _titled(t: Table, label: str) -> Table:
    return Table(f"{file_label(label)}-{t.key}", f"{label}: {t.title}", t.header, t.rows, t.note)


def write_multi_report(groups: Sequence[PlannerGroup], out_dir: str | Path, source: str,
                       run_dir: Path | None = None, plots: bool = True) -> MultiReportFiles:
    """Write the per-planner report of a run with several planners into ``out_dir``.

    Raises:
        InputError: ``out_dir`` cannot be created or written.
    """
    out = Path(out_dir)
    make_dir(out)
    sections: list[PlannerSection] = []
    images: dict[str, bytes] = {}
    skipped: str | None = None
    for g in groups:
        label = g.name
        report = build_report(g.trials, f"{source} (planner {label})", g.raw)
        drawn, skipped = draw(report, g.trials, plots, prefix=f"{file_label(label)}-")
        images.update(drawn)
        sections.append(PlannerSection(label, report, report_tables(report), tuple(drawn)))
    comparison = comparison_table(sections)
    n = sum(s.report.n for s in sections)
    md = "\n".join([f"# Evaluation report: {source}", "", *settings_markdown(run_dir, source),
                    f"{n} trials of {len(sections)} planners ({', '.join(s.label for s in sections)}), "
                    "reported per planner.", "", table_markdown(comparison),
                    *(_section_markdown(s) for s in sections)])
    data: dict[str, object] = {
        "report_version": REPORT_VERSION, "source": source, "n": n,
        "planners": [s.label for s in sections], "comparison": table_json(comparison),
        "by_planner": {s.label: to_json(s.report, s.tables) for s in sections},
    }
    body = [f"<p class='note'>{n} trials of {len(sections)} planners, reported per planner.</p>",
            table_html(comparison)]
    for s, g in zip(sections, groups, strict=True):
        mine = {name: images[name] for name in s.plots}
        body.append(f'<h1 id="planner-{escape(file_label(s.label))}">Planner {escape(s.label)}</h1>'
                    + intro(s.report.n, s.report.not_measured) + plots_html(mine)
                    + "".join(table_html(_titled(t, s.label)) for t in s.tables)
                    + trials_html(g.trials, g.raw, run_dir, heading=f"{s.label}: trials",
                                anchor=f"trials-{file_label(s.label)}"))
    md_path, js_path, html_path = out / "report.md", out / "report.json", out / "report.html"
    try:
        for name, png in images.items():
            write_atomic(out / name, png)
        write_atomic(md_path, md.encode("utf-8"))
        write_atomic(js_path, (json.dumps(data, indent=2, ensure_ascii=False) + "\n").encode("utf-8"))
        write_atomic(html_path, page(source, "".join(body)).encode("utf-8"))
    except OSError as exc:
        raise InputError(str(out), f"cannot write the report ({exc.strerror or exc})") from None
    return MultiReportFiles(tuple(sections), comparison, md_path, js_path, html_path,
                            tuple(out / name for name in images), skipped)


def multi_json(files: MultiReportFiles) -> jsonio.JsonObject:
    """The JSON written to report.json, read back."""
    data: jsonio.JsonObject = json.loads(files.json.read_text(encoding="utf-8"))
    return data
