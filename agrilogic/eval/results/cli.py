"""``agrilogic results``: run every results row's campaign (resuming), then write RESULTS.md.

``add_results_parser(subparsers)`` registers the command (light: imported at every start-up);
the handler, :mod:`agrilogic.eval.results.commands`, is imported when the command runs.
"""

from __future__ import annotations

import argparse
from types import ModuleType

from agrilogic.cli.dispatch import Lazy

EPILOG = ("Runs the campaigns of the selected rows one after another with fixed seeds (a row already complete "
          "in --out is skipped by the campaign runner itself, a partial one resumed), replays each row, then "
          "writes the page from every row found in --out; rows never run are marked 'not run in this session'. "
          "Every default path is under the current directory (never the installed package). Full: RESULTS.md "
          "and results/ in the current directory, campaigns in runs/results/full. --quick: 10 trials per row, "
          "everything under runs/results/quick. --no-run where no campaign has run writes nothing (exit 2), so "
          "a measured page is never replaced by empty rows. Exit codes: 0 written (a failed campaign is "
          "reported on the page and makes the exit code 1), 2 unusable input.")


def _commands() -> ModuleType:
    # loaded on dispatch, so a command pays only for its own imports
    from agrilogic.eval.results import commands

    return commands


def add_results_parser(subparsers: argparse._SubParsersAction[argparse.ArgumentParser]) -> argparse.ArgumentParser:
    """Register ``results [--quick] [--out DIR] [--only ROW] [--no-run] ...``."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "results", help="run the results campaigns and write RESULTS.md beside the paper's tables",
        description="One command for every result we claim: planners rules, asp, llm (choices, free) x "
                    "perception gt, noise:paper_sgdet, sgg on the paper mix and the embedded arm, plus rules/asp "
                    "on the RB-Y1 URDF; every metric of Tables 5, 7-11 and 13 beside the paper's, both readings "
                    "of its ambiguous definitions, the oracle and counterfactual replays, and Table 6 for the "
                    "shipped perception model.",
        epilog=EPILOG)
    p.add_argument("--quick", action="store_true", help="10 trials per row (CI-sized); default out runs/results/quick")
    p.add_argument("--out", metavar="DIR", help="campaign folders (default runs/results/full or runs/results/quick)")
    p.add_argument("--only", action="append", default=[], metavar="ROW",
                   help="run only these rows (repeat or comma-separate; see --list); the page still lists every row")
    p.add_argument("--page", metavar="FILE",
                   help="where to write the page (default ./RESULTS.md; --quick: OUT/RESULTS.md); "
                        "its small artefacts go to results/ beside it")
    p.add_argument("--no-run", action="store_true", help="run nothing: regenerate the page from what --out holds")
    p.add_argument("--no-replay", action="store_true", help="skip the oracle and counterfactual replays")
    p.add_argument("--list", action="store_true", help="print the rows and their campaign commands, run nothing")
    p.add_argument("--trials", type=int, metavar="N", help="override N of every row (smoke tests)")
    p.add_argument("--width", type=int, default=640, help="camera image width [px] (640)")
    p.add_argument("--height", type=int, default=360, help="camera image height [px] (360)")
    p.add_argument("--arms", choices=("robot", "proxy"), default="robot",
                   help="robot: the embedded arm's feasibility gate (default); proxy: the reach proxy (tests)")
    p.add_argument("--jobs", type=int, default=1, help="trials in parallel per campaign (1)")
    p.add_argument("--seed", type=int, default=0, help="campaign seed of every row (0)")
    p.set_defaults(func=Lazy(_commands, "cmd_results"))
    return p
