"""``agrilogic report``: the Section 4 metrics, tables, plots and HTML page of a run or a plain table.

``add_report_parser(subparsers)`` registers the command; its handler returns the exit
code and raises :class:`~agrilogic.errors.InputError` for unusable input (the main CLI
prints it as one line and exits 2). A run with several planners is reported per planner
(:mod:`agrilogic.eval.report.multi_planner`); ``--planner LABEL`` reports one planner's trials.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from agrilogic.errors import InputError
from agrilogic.eval.records.log import load_campaign
from agrilogic.eval.records.table import COLUMNS, load_table
from agrilogic.eval.report.multi_planner import file_label, multi_json, write_multi_report
from agrilogic.eval.report.planner_split import PlannerGroup, parse_names, select, split
from agrilogic.eval.report.terminal import summary
from agrilogic.eval.report.writer import to_json, write_report

#: The campaign log's file name inside a run directory.
LOG_NAME = "trials.jsonl"
TABLE_NAME = "trials.csv"
EPILOG = ("Writes report.md, report.json, report.html (self-contained) and PNG plots into --out; a run with "
          "several planners gets a side-by-side table and one section per planner. "
          "Exit codes: 0 written, 2 unusable input or an unknown --planner (one line on stderr).")


def add_report_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``report [RUN_DIR] [--table trials.csv] [--out DIR] [--json] [--no-plots]``."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "report", help="compute the paper's Section 4 metrics and write a report",
        description="Every metric of the paper's Tables 5, 7, 8, 9, 10, 11 and 13 (PSR, FnE, CAS, V_plan, "
                    "V_strict, DA, TPA, CDA, TSA, HR, ASR, successful-and-safe, UEPR, execution times, "
                    "VF-DA, VEC, ARI, P(v and e)), the cooperation-flip attribution with Fisher's exact test, "
                    "and a side-by-side table against the paper's published numbers, from a campaign folder "
                    "or from a plain per-trial CSV table.",
        epilog=EPILOG)
    p.add_argument("run_dir", nargs="?", metavar="RUN_DIR",
                   help=f"a campaign folder holding {LOG_NAME} (records as 'agrilogic/schemas/trial.schema.json'), "
                        f"or a .jsonl file itself")
    p.add_argument("--table", metavar="TRIALS_CSV",
                   help="a plain per-trial table instead of a campaign, with the columns "
                        + ",".join(COLUMNS) + " (booleans true/false or 1/0)")
    p.add_argument("--out", metavar="DIR",
                   help="where to write the report (default: RUN_DIR/report, or TABLE_STEM-report beside the table)")
    p.add_argument("--json", action="store_true", help="print the report as JSON on stdout (files are still written)")
    p.add_argument("--planner", action="append", default=None, metavar="LABEL",
                   help="report only this planner's trials (a label of the run: rules, asp, llm-free ...; "
                        "repeat or comma-separate for several; default: every planner, each in its own section); "
                        "default --out RUN_DIR/report/LABEL")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots (faster; no matplotlib needed)")
    p.set_defaults(func=cmd_report)
    return p


def _inputs(args: argparse.Namespace) -> tuple[str, Any, Path]:
    """(kind, path, default out dir) with kind 'table' or 'campaign'."""
    if args.run_dir and args.table:
        raise InputError("report", "give RUN_DIR or --table, not both")
    if args.table:
        table = Path(args.table)
        return "table", table, table.parent / f"{table.stem}-report"
    if not args.run_dir:
        raise InputError("report", "nothing to report on: give RUN_DIR or --table TRIALS_CSV")
    run = Path(args.run_dir)
    if run.is_file():
        return ("table" if run.suffix == ".csv" else "campaign"), run, run.parent / "report"
    if not run.is_dir():
        raise InputError(str(run), "no such run directory")
    if (run / LOG_NAME).is_file():
        return "campaign", run / LOG_NAME, run / "report"
    if (run / TABLE_NAME).is_file():
        return "table", run / TABLE_NAME, run / "report"
    raise InputError(str(run), f"not a run directory (no {LOG_NAME} or {TABLE_NAME} in it)")


def _groups(args: argparse.Namespace, trials: Any, raw: Any, path: Path) -> tuple[PlannerGroup, ...]:
    groups = split(trials, raw)
    names = parse_names(args.planner)
    return select(groups, names, str(path)) if names else groups


def cmd_report(args: argparse.Namespace) -> int:
    """Load the trials, write the report, print where it went (or the JSON). Returns 0."""
    kind, path, default_out = _inputs(args)
    if kind == "campaign":
        log = load_campaign(path)
        trials, raw, run_dir = log.records, log.raw, path.parent
    else:
        trials, raw, run_dir = load_table(path), None, None
    groups = _groups(args, trials, raw, path)
    names = parse_names(args.planner)
    if names:
        default_out = default_out / "+".join(file_label(n) for n in names)
    out = Path(args.out) if args.out else default_out
    if len(groups) > 1:
        return _multi(args, groups, out, path, run_dir)
    (group,) = groups
    source = f"{path} (planner {group.label})" if names else str(path)
    files = write_report(group.trials, out, source, raw=group.raw, run_dir=run_dir, plots=not args.no_plots)
    report = files.report
    if args.json:
        print(json.dumps(to_json(report, files.tables), indent=2, ensure_ascii=False))
        return 0
    print(f"{report.n} trials from {source}")
    print("\n".join(summary(report)))
    written = [files.markdown, files.json, files.html, *files.plots]
    print("wrote " + ", ".join(str(p) for p in written))
    if files.plots_skipped and not args.no_plots:
        print(f"plots skipped: {files.plots_skipped}", file=sys.stderr)
    return 0


def _multi(args: argparse.Namespace, groups: tuple[PlannerGroup, ...], out: Path, path: Path,
           run_dir: Path | None) -> int:
    files = write_multi_report(groups, out, str(path), run_dir=run_dir, plots=not args.no_plots)
    if args.json:
        print(json.dumps(multi_json(files), indent=2, ensure_ascii=False))
        return 0
    n = sum(s.report.n for s in files.sections)
    print(f"{n} trials from {path}, {len(files.sections)} planners, one section each "
          f"(one planner alone: --planner {files.sections[0].label})")
    for s in files.sections:
        print(f"  {s.label} ({s.report.n} trials):")
        print("\n".join(summary(s.report, indent="    ")))
    written = [files.markdown, files.json, files.html, *files.plots]
    print("wrote " + ", ".join(str(p) for p in written))
    if files.plots_skipped and not args.no_plots:
        print(f"plots skipped: {files.plots_skipped}", file=sys.stderr)
    return 0
