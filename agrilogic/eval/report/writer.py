"""Write a run's report: Markdown, JSON, PNG plots and one self-contained HTML page.

``write_report`` builds the :class:`~agrilogic.eval.report.tables.Report` once and renders it
everywhere; every file is written atomically (a temporary file, then a rename), so a
reader never sees half a report.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.eval.records.record import TrialRecord
from agrilogic.eval.records.trial_json import TrialJson
from agrilogic.eval.report.cooperation import cooperation_section
from agrilogic.eval.report.header import settings_markdown, summary_markdown
from agrilogic.eval.report.html import caption, to_html
from agrilogic.eval.report.readings import readings_json, readings_table
from agrilogic.eval.report.tables import Report, Table, build_report, build_tables

#: Version of report.json's layout (2: metrics a run did not measure are null with a ``reason``;
#: ``not_measured``, ``sgg_recall``; a multi-planner run reports ``by_planner``).
REPORT_VERSION = 2
#: Why the plots are missing when matplotlib is not installed.
NO_MATPLOTLIB = "matplotlib is not installed (pip install 'agrilogic[eval]')"


@dataclass(frozen=True)
class ReportFiles:
    """What :func:`write_report` wrote, and the report it rendered."""

    report: Report
    tables: tuple[Table, ...]
    markdown: Path
    json: Path
    html: Path
    plots: tuple[Path, ...]
    plots_skipped: str | None


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def table_markdown(t: Table) -> str:
    """One table as GitHub-flavoured Markdown, with its title and note."""
    lines = [f"## {t.title}", "", "| " + " | ".join(_cell(h) for h in t.header) + " |",
             "|" + "|".join("---" for _ in t.header) + "|"]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in t.rows]
    if t.note:
        lines += ["", t.note]
    return "\n".join(lines) + "\n"


def intro_markdown(report: Report) -> list[str]:
    """The paragraph under the title (and the warning of a decision-only run)."""
    parts = [f"{report.n} trials. Every rate is shown with its counts. Metric definitions and the "
             "denominator note: docs/evaluation.md.", ""]
    if report.not_measured:
        parts += [f"**Execution not measured ({report.not_measured})**: the trials stopped after the motion "
                  "screening, so every execution metric reads \"not measured\".", ""]
    return parts


def plots_markdown(plots: Sequence[str]) -> list[str]:
    return [f"![{caption(name)}]({name})\n\n{caption(name)}\n" for name in plots]


def to_markdown(report: Report, tables: Sequence[Table], plots: Sequence[str] = (),
                settings: Sequence[str] = (), cooperation: Sequence[str] = ()) -> str:
    """The whole report as Markdown; ``plots`` are PNG file names beside it; ``settings`` the lines of
    :func:`~agrilogic.eval.report.header.settings_markdown`, shown first, before the five-line summary;
    ``cooperation`` the lines of :func:`~agrilogic.eval.report.cooperation.cooperation_section`, after the
    tables."""
    parts = [f"# Evaluation report: {report.source}", "", *settings, *summary_markdown(report),
             *intro_markdown(report)]
    parts += [table_markdown(t) for t in tables]
    if cooperation:
        parts.append("\n".join(cooperation))
    if plots:
        parts.append("## Plots\n")
        parts += plots_markdown(plots)
    return "\n".join(parts)


def to_json(report: Report, tables: Sequence[Table]) -> dict[str, object]:
    """Machine-readable report: every metric with its counts, and every table's cells."""
    a = report.attribution
    return {
        "report_version": REPORT_VERSION,
        "source": report.source,
        "n": report.n,
        "not_measured": report.not_measured,
        "metrics": {k: v.to_json() for k, v in report.values.items()},
        "attribution": {
            "table": a.table, "observed": a.observed,
            "flips": [{"trial_id": f.trial_id, "task_ref": f.task_ref, "kind": f.kind, "cause": f.cause,
                       "observed": f.observed} for f in a.flips],
            "fisher": {"table": a.fisher.table, "odds_ratio": _finite(a.fisher.odds_ratio),
                       "p_value": a.fisher.p_value},
            "oracle_bound": a.oracle_bound.to_json(), "perception": a.perception.to_json(),
        },
        "paper": [{"key": r.published.key, "source": r.published.source, "paper": r.published.printed,
                   "ours": r.ours, "match": r.match} for r in report.comparison],
        "readings": readings_json(),
        "sgg_recall": None if report.sgg is None else report.sgg.to_json(),
        "tables": {t.key: table_json(t) for t in tables},
    }


def table_json(t: Table) -> dict[str, object]:
    return {"title": t.title, "header": list(t.header), "rows": [list(r) for r in t.rows], "note": t.note}


def _finite(x: float) -> float | str:
    return x if x == x and abs(x) != float("inf") else str(x)


def report_tables(report: Report) -> tuple[Table, ...]:
    """The paper's tables laid out over the run, then both readings of its ambiguous definitions."""
    return (*build_tables(report), readings_table(report))


def make_dir(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(str(out), f"cannot create the report folder ({exc.strerror or exc})") from None


def draw(report: Report, trials: Sequence[TrialRecord], plots: bool, prefix: str = "") -> tuple[dict[str, bytes],
                                                                                                 str | None]:
    """The report's PNGs by file name, and why there are none (or None)."""
    if not plots:
        return {}, "plots not requested"
    try:
        from agrilogic.eval.report.plots import all_plots  # lazily: plots imports matplotlib (the eval extra)
    except ImportError:  # pragma: no cover - exercised only without the eval extra
        return {}, NO_MATPLOTLIB
    return all_plots(report, trials, prefix), None


def write_report(trials: Sequence[TrialRecord], out_dir: str | Path, source: str,
                 raw: Sequence[TrialJson] | None = None, run_dir: Path | None = None,
                 plots: bool = True) -> ReportFiles:
    """Write report.md, report.json, the PNG plots and report.html into ``out_dir``.

    Args:
        trials: the trials to report on.
        out_dir: the folder to write into (created if missing).
        source: what the trials came from (shown in the title).
        raw: the campaign's raw JSON records, for the per-trial sections of the HTML page.
        run_dir: where image paths in ``raw`` are relative to.
        plots: draw the PNGs (skipped, with a reason, when matplotlib is not installed).

    Raises:
        InputError: ``out_dir`` cannot be created or written.
    """
    out = Path(out_dir)
    make_dir(out)
    report = build_report(trials, source, raw)
    tables = report_tables(report)
    images, skipped = draw(report, trials, plots)
    try:
        for name, png in images.items():
            write_atomic(out / name, png)
        md, js, html = out / "report.md", out / "report.json", out / "report.html"
        settings = settings_markdown(run_dir, source)
        coop = cooperation_section(raw) if raw else []
        write_atomic(md, to_markdown(report, tables, tuple(images), settings, coop).encode("utf-8"))
        write_atomic(js, (json.dumps(to_json(report, tables), indent=2, ensure_ascii=False) + "\n").encode("utf-8"))
        write_atomic(html, to_html(report, tables, images, trials, raw, run_dir).encode("utf-8"))
    except OSError as exc:
        raise InputError(str(out), f"cannot write the report ({exc.strerror or exc})") from None
    return ReportFiles(report, tables, md, js, html, tuple(out / n for n in images), skipped)
