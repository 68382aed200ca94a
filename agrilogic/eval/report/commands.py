"""The handler of ``agrilogic report``: load a run or a table, write the report, say where it went.

Its parser is built in :mod:`agrilogic.eval.report.cli`, which imports this module only when the
command runs. The handler returns the exit code and raises :class:`~agrilogic.errors.InputError`
for unusable input (the main CLI prints it as one line and exits 2).
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from agrilogic.errors import InputError
from agrilogic.eval.records.labels import file_label, shown
from agrilogic.eval.records.log import load_campaign
from agrilogic.eval.records.log_writer import LOG_NAME
from agrilogic.eval.records.record import TrialRecord
from agrilogic.eval.records.table import load_table
from agrilogic.eval.records.trial_json import TrialJson
from agrilogic.eval.report.multi_planner import multi_json, write_multi_report
from agrilogic.eval.report.planner_split import PlannerGroup, parse_names, select, split
from agrilogic.eval.report.terminal import summary
from agrilogic.eval.report.writer import to_json, write_report

#: The plain per-trial table's file name inside a run directory.
TABLE_NAME = "trials.csv"


def _inputs(args: argparse.Namespace) -> tuple[str, Path, Path]:
    """(kind, path, default out dir) with kind 'table' or 'campaign'."""
    if args.run_dir and args.table:
        raise InputError("report", "give RUN_DIR or --table, not both")
    if args.table:
        table = Path(args.table)
        return "table", table, Path(f"{table.stem}-report")  # in the current directory, never beside the table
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


def _groups(args: argparse.Namespace, trials: Sequence[TrialRecord], raw: Sequence[TrialJson] | None,
            path: Path) -> tuple[PlannerGroup, ...]:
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
    print(shown(f"{report.n} trials from {source}"))  # a label from the log reaches the terminal escaped
    print("\n".join(shown(line) for line in summary(report)))
    written = [files.markdown, files.json, files.html, *files.plots]
    print(shown("wrote " + ", ".join(str(p) for p in written)))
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
    print(shown(f"{n} trials from {path}, {len(files.sections)} planners, one section each "
                f"(one planner alone: --planner {files.sections[0].label})"))
    for s in files.sections:
        print(shown(f"  {s.label} ({s.report.n} trials):"))
        print("\n".join(shown(line) for line in summary(s.report, indent="    ")))
    written = [files.markdown, files.json, files.html, *files.plots]
    print(shown("wrote " + ", ".join(str(p) for p in written)))
    if files.plots_skipped and not args.no_plots:
        print(f"plots skipped: {files.plots_skipped}", file=sys.stderr)
    return 0
