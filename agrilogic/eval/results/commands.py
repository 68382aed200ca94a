"""The handler of ``agrilogic results``: run every selected row's campaign (resuming), then write the page.

Its parser is built in :mod:`agrilogic.eval.results.cli`, which imports this module only when the
command runs. The handler returns the exit code and raises :class:`~agrilogic.errors.InputError`
for unusable input (one line, exit 2).
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from pathlib import Path
from types import FrameType

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.eval.results.collect import RowResult, collect
from agrilogic.eval.results.markdown import render
from agrilogic.eval.results.plot import summary_svg
from agrilogic.eval.results.rows import (
    Row,
    Settings,
    all_rows,
    campaign_argv,
    invocations,
    robot_missing,
    run_campaign_of,
    select_rows,
    shown_command,
    with_trials,
)
from perception.shipped import DEFAULT_MODEL, EVAL, SHIPPED_DIR

EVAL_JSON = SHIPPED_DIR / DEFAULT_MODEL / EVAL


def _paths(args: argparse.Namespace) -> tuple[Path, Path]:
    """(--out, --page), the defaults under the current directory (never the installed package)."""
    out = Path(args.out) if args.out else Path("runs") / "results" / ("quick" if args.quick else "full")
    page = Path(args.page) if args.page else (out / "RESULTS.md" if args.quick else Path("RESULTS.md"))
    return out.resolve(), page.resolve()


def _write_page(args: argparse.Namespace, rows: tuple[Row, ...], out: Path, page: Path,
                settings: Settings) -> tuple[RowResult, ...]:
    """Collect every row from ``out`` (reports, cached replays) and write the page atomically."""
    try:
        page.parent.mkdir(parents=True, exist_ok=True)
        results = collect(rows, out, page, page.parent / "results", replay=not args.no_replay)
    except OSError as exc:
        raise InputError(str(page.parent), f"cannot write the results ({exc.strerror or exc})") from None
    mode = ("quick: 10 trials per row" if args.quick and args.trials is None
            else f"{args.trials} trials per row" if args.trials else "full")
    text = render(results, settings, mode, time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
                  "agrilogic results" + (" --quick" if args.quick else ""), EVAL_JSON)
    svg = summary_svg(results)
    if svg is not None:
        (page.parent / "results").mkdir(parents=True, exist_ok=True)
        write_atomic(page.parent / "results" / "summary.svg", svg)
    write_atomic(page, text.encode("utf-8"))
    print(f"wrote {page} ({sum(1 for r in results if r.measured)} of {len(results)} rows measured)", flush=True)
    return results


def cmd_results(args: argparse.Namespace) -> int:
    """Run the selected rows, then write the page. Returns 0, or 1 when a campaign failed."""
    if args.trials is not None and args.trials < 1:
        raise InputError("--trials", f"must be >= 1, got {args.trials}")
    if args.jobs < 1:
        raise InputError("--jobs", f"must be >= 1, got {args.jobs}")
    rows = with_trials(all_rows(args.quick), args.trials)
    try:
        chosen = select_rows(rows, args.only)
    except ValueError as exc:
        raise InputError("--only", str(exc)) from None
    out, page = _paths(args)
    settings = Settings(args.seed, args.width, args.height, args.arms, args.jobs)
    if args.list:
        for r in chosen:
            print(f"{r.key:22} N={r.trials:<4} {shown_command(campaign_argv(r, chosen, out, settings), out)}")
        return 0
    previous = signal.signal(signal.SIGTERM, _interrupt)  # a background run is stopped with SIGTERM
    try:
        return _run(args, rows, chosen, out, page, settings)
    finally:
        signal.signal(signal.SIGTERM, previous)


def _interrupt(signum: int, frame: FrameType | None) -> None:
    raise KeyboardInterrupt


def _run(args: argparse.Namespace, rows: tuple[Row, ...], chosen: tuple[Row, ...], out: Path, page: Path,
         settings: Settings) -> int:
    failed = 0
    done: set[str] = set()
    if not args.no_run:
        for r in chosen:
            why = robot_missing(r)
            if why is not None:
                print(f"{r.key}: skipped ({why})", flush=True)
                continue
            if r.campaign in done:
                continue
            done.add(r.campaign)
            print(f"{r.key}: running {r.campaign} ...", flush=True)
            entry = run_campaign_of(r, chosen, out, settings)
            print(f"{r.key}: exit {entry['exit']} after {entry['wall_s']} s", flush=True)
            failed += entry["exit"] != 0
            _write_page(args, rows, out, page, settings)  # after every campaign: an interrupted run still has a page
    if not done:  # --no-run, or nothing to run: the page from what --out holds
        if not any(invocations(out / r.campaign) for r in rows):
            # a page of empty rows would overwrite a measured one (RESULTS.md of a fresh clone)
            raise InputError(str(out), f"no results campaign has run here, so there is nothing to write to {page} "
                                       f"(run 'agrilogic results' first, or give --out the folder holding the runs)")
        _write_page(args, rows, out, page, settings)
    if failed:
        print(f"{failed} campaign(s) failed; see the page's status column", file=sys.stderr)
    return 1 if failed else 0
