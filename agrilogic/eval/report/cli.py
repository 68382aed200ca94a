"""``agrilogic report``: the Section 4 metrics, tables, plots and HTML page of a run or a plain table.

``add_report_parser(subparsers)`` registers the command (light: imported at every start-up);
its handler, :mod:`agrilogic.eval.report.commands`, is imported when the command runs. A run
with several planners is reported per planner (:mod:`agrilogic.eval.report.multi_planner`);
``--planner LABEL`` reports one planner's trials.
"""

from __future__ import annotations

import argparse
from types import ModuleType

from agrilogic.cli.dispatch import Lazy
from agrilogic.eval.records.log_writer import LOG_NAME
from agrilogic.eval.records.table import COLUMNS

EPILOG = ("Writes report.md, report.json, report.html (self-contained) and PNG plots into --out; a run with "
          "several planners gets a side-by-side table and one section per planner. "
          "Exit codes: 0 written, 2 unusable input or an unknown --planner (one line on stderr).")


def _commands() -> ModuleType:
    # loaded on dispatch, so a command pays only for its own imports
    from agrilogic.eval.report import commands

    return commands


def add_report_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> argparse.ArgumentParser:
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
                   help="where to write the report (default: RUN_DIR/report, or ./TABLE_STEM-report in the current "
                        "directory for --table)")
    p.add_argument("--json", action="store_true", help="print the report as JSON on stdout (files are still written)")
    p.add_argument("--planner", action="append", default=None, metavar="LABEL",
                   help="report only this planner's trials (a label of the run: rules, asp, llm-free ...; "
                        "repeat or comma-separate for several; default: every planner, each in its own section); "
                        "default --out RUN_DIR/report/LABEL")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots (faster; no matplotlib needed)")
    p.set_defaults(func=Lazy(_commands, "cmd_report"))
    return p
