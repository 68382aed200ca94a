"""Benchmark: two source trees, before and after, runs alternated A B A B on the same machine.

Issue #30 ("measured before and after on the same machine, runs alternated"): CLI start-up
(``python -m agrilogic --help``), verifier latency (``agrilogic check`` on an examples/ scene and
plan, as a whole process and per call of ``agrilogic.cli.main`` inside one process), a small
campaign's wall time per trial, and the peak resident memory of each process (``os.wait4``: the
child and its waited-for descendants). Each tree runs with the same interpreter and
``PYTHONPATH=<tree>`` (benchmarks/tree_env.py also maps ``agrilogic.asp`` and the other
``package-dir`` packages into the tree, and checks where every package loads from). One warm-up
``--help`` per tree first (the bytecode cache). The first campaign of each tree is then compared
record by record without timings (benchmarks/records_diff.py); so are each tree's first two (the
campaign's own determinism). Prints a Markdown table: medians, B/A.

Run:  git worktree add --detach ../before <commit>
      nice -n 10 .venv/bin/python benchmarks/pipeline_sweep.py --a ../before --b . [--startups 10]
      [--checks 10] [--campaigns 2] [--trials 5] [--planner rules,asp] [--no-execute]
      [--campaign-arg=--arms=proxy ...] [--out DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from machine import cpu_name  # benchmarks/machine.py
from records_diff import diff_runs, load_records  # benchmarks/records_diff.py
from tree_env import check_tree, tree_env, write_boot  # benchmarks/tree_env.py

SCENE = "examples/fig4_leaf_occlusion.json"
PLAN = "examples/fig4_leaf_occlusion.plan.json"

#: The verifier's latency inside one process: ``agrilogic.cli.main(["check", SCENE, PLAN])`` called
#: ``argv[1]`` + 1 times, the first (which loads the modules) left out; writes ``argv[2]`` (JSON).
INPROC = f"""
import contextlib, io, json, sys, time
from agrilogic.cli import main
calls, out = int(sys.argv[1]), sys.argv[2]
times, codes = [], set()
for _ in range(calls + 1):
    sink = io.StringIO()
    with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
        t0 = time.perf_counter()
        codes.add(main(["check", "{SCENE}", "{PLAN}"]))
        times.append(time.perf_counter() - t0)
with open(out, "w") as f:
    json.dump({{"s": times[1:], "codes": sorted(codes)}}, f)
"""


@dataclass(frozen=True)
class Sample:
    """One measured process."""

    wall_s: float
    peak_rss_kib: int
    returncode: int


@dataclass(frozen=True)
class Side:
    """One tree under test."""

    label: str
    tree: Path
    env: Mapping[str, str]
    cwd: Path


def measure(argv: Sequence[str], env: Mapping[str, str], cwd: Path, timeout_s: float) -> Sample:
    """Run ``argv`` once: wall time, peak RSS (``ru_maxrss`` of ``wait4``, KiB on Linux), exit code.
    Output goes to a scratch file; a process past ``timeout_s`` is killed (exit code negative)."""
    with tempfile.TemporaryFile() as sink:
        t0 = time.perf_counter()
        proc = subprocess.Popen(list(argv), env=dict(env), cwd=cwd, stdout=sink, stderr=sink)
        timer = threading.Timer(timeout_s, proc.kill)
        timer.start()
        try:
            _, status, usage = os.wait4(proc.pid, 0)
        finally:
            timer.cancel()
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
    return Sample(wall, usage.ru_maxrss, proc.returncode)


def alternate(sides: Sequence[Side], repeats: int) -> Iterator[tuple[int, Side]]:
    """``(i, side)`` for ``i`` in ``range(repeats)``, the sides in turn: A B A B ..."""
    for i in range(repeats):
        for side in sides:
            yield i, side


def ratio(a: float, b: float) -> str:
    """``b / a`` to two decimals, or ``-`` when ``a`` is 0."""
    return f"{b / a:.2f}" if a else "-"


def table(rows: Sequence[tuple[str, Sequence[float], Sequence[float], str]], labels: tuple[str, str]) -> str:
    """A Markdown table: per row (name, A's values, B's values, format) the two medians, B/A and the counts."""
    head = f"| measure | {labels[0]} | {labels[1]} | B / A | runs |\n|---|---:|---:|---:|---:|\n"
    body = []
    for name, a, b, fmt in rows:
        ma, mb = statistics.median(a), statistics.median(b)
        body.append(f"| {name} | {fmt.format(ma)} | {fmt.format(mb)} | {ratio(ma, mb)} | {len(a)}+{len(b)} |")
    return head + "\n".join(body) + "\n"


def _commit(tree: Path) -> str:
    proc = subprocess.run(["git", "-C", str(tree), "rev-parse", "--short", "HEAD"], capture_output=True,
                          text=True, check=False)
    dirty = subprocess.run(["git", "-C", str(tree), "status", "--porcelain", "--untracked-files=no"],
                           capture_output=True, text=True, check=False).stdout.strip()
    return (proc.stdout.strip() or "no git") + (" + uncommitted changes" if dirty else "")


def _series(python: str, sides: Sequence[Side], argv_of: Sequence[str] | Callable[[Side, int], Sequence[str]],
            repeats: int, timeout_s: float, what: str) -> dict[str, list[Sample]]:
    out: dict[str, list[Sample]] = {s.label: [] for s in sides}
    for i, side in alternate(sides, repeats):
        argv = argv_of(side, i) if callable(argv_of) else argv_of
        sample = measure([python, "-m", "agrilogic", *argv], side.env, side.cwd, timeout_s)
        out[side.label].append(sample)
        print(f"  {what} {side.label} #{i}: {sample.wall_s:.3f} s, {sample.peak_rss_kib / 1024:.0f} MiB, "
              f"exit {sample.returncode}", file=sys.stderr)
    codes = {label: sorted({s.returncode for s in samples}) for label, samples in out.items()}
    if len({tuple(c) for c in codes.values()}) > 1:
        print(f"  NOTE {what}: exit codes differ between trees: {codes}", file=sys.stderr)
    return out


def _inproc(python: str, sides: Sequence[Side], repeats: int, calls: int, timeout_s: float,
            scratch: Path) -> dict[str, list[float]]:
    """Per process (alternated A B A B), the median seconds of one in-process ``check`` call (:data:`INPROC`)."""
    out: dict[str, list[float]] = {s.label: [] for s in sides}
    for i, side in alternate(sides, repeats):
        result = scratch / f"inproc_{side.label}{i}.json"
        sample = measure([python, "-c", INPROC, str(calls), str(result)], side.env, side.cwd, timeout_s)
        if sample.returncode != 0:
            raise RuntimeError(f"in-process check in {side.tree} failed (exit {sample.returncode})")
        data = json.loads(result.read_text())
        out[side.label].append(statistics.median(data["s"]))
        print(f"  check in-process {side.label} #{i}: {1000 * out[side.label][-1]:.2f} ms, "
              f"exit codes {data['codes']}", file=sys.stderr)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="pipeline_sweep.py", description=__doc__.splitlines()[0])
    ap.add_argument("--a", type=Path, required=True, help="tree A (before), e.g. a git worktree")
    ap.add_argument("--b", type=Path, required=True, help="tree B (after)")
    ap.add_argument("--startups", type=int, default=10, help="--help runs per tree (default 10)")
    ap.add_argument("--checks", type=int, default=10, help="check runs per tree (default 10)")
    ap.add_argument("--calls", type=int, default=50,
                    help="in-process check calls per process, one process per --checks run (default 50)")
    ap.add_argument("--campaigns", type=int, default=2, help="campaign runs per tree (default 2)")
    ap.add_argument("--trials", type=int, default=5, help="trials per campaign (default 5)")
    ap.add_argument("--planner", default="rules,asp", help="campaign --planner (default rules,asp)")
    ap.add_argument("--perception", default="gt", help="campaign --perception (default gt)")
    ap.add_argument("--no-execute", action="store_true", help="campaign --no-execute (no simulated execution)")
    ap.add_argument("--campaign-arg", action="append", default=[], metavar="ARG",
                    help="extra campaign argument (repeatable; write --campaign-arg=--arms=proxy)")
    ap.add_argument("--out", type=Path, help="keep the campaign runs here (default: a scratch folder)")
    ap.add_argument("--timeout", type=float, default=1800.0, help="per-process limit [s] (default 1800)")
    args = ap.parse_args(argv)
    if args.out is not None and args.out.exists() and any(args.out.iterdir()):
        ap.error(f"--out {args.out}: not empty (a campaign folder there would be resumed, not re-run)")
    python = sys.executable
    with tempfile.TemporaryDirectory(prefix="pipeline_sweep_") as tmp:
        boot = write_boot(Path(tmp) / "boot")
        runs = args.out or Path(tmp) / "runs"
        sides: list[Side] = []
        for label, tree in (("A", args.a), ("B", args.b)):
            cwd = Path(tmp) / f"cwd_{label}"
            cwd.mkdir()
            (cwd / "examples").symlink_to((tree / "examples").resolve())
            side = Side(label, tree.resolve(), tree_env(tree, boot), cwd)
            origins = check_tree(python, tree, side.env, cwd)
            print(f"# {label} = {side.tree} ({_commit(tree)}): " + ", ".join(f"{k} from {v}"
                  for k, v in origins.items()), file=sys.stderr)
            measure([python, "-m", "agrilogic", "--help"], side.env, cwd, args.timeout)  # warm-up
            sides.append(side)
        load0 = os.getloadavg()
        t0 = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
        helps = _series(python, sides, ["--help"], args.startups, args.timeout, "--help")
        checks = _series(python, sides, ["check", SCENE, PLAN], args.checks, args.timeout, "check")
        inproc = _inproc(python, sides, args.checks, args.calls, args.timeout, Path(tmp))
        camp_extra = ["--no-execute"] if args.no_execute else []

        def campaign_argv(side: Side, i: int) -> list[str]:
            return ["campaign", "--trials", str(args.trials), "--planner", args.planner, "--perception",
                    args.perception, "--out", str(runs / f"{side.label}{i}"), "--no-progress",
                    *camp_extra, *args.campaign_arg]

        camps = _series(python, sides, campaign_argv, args.campaigns, args.timeout, "campaign")
        load1 = os.getloadavg()
        def wall(series: dict[str, list[Sample]], per: int = 1) -> tuple[list[float], list[float]]:
            return [s.wall_s / per for s in series["A"]], [s.wall_s / per for s in series["B"]]

        def mib(series: dict[str, list[Sample]]) -> tuple[list[float], list[float]]:
            return [s.peak_rss_kib / 1024 for s in series["A"]], [s.peak_rss_kib / 1024 for s in series["B"]]

        rows = [
            ("CLI start-up `--help` [s]", *wall(helps), "{:.3f}"),
            ("`check` fig4, whole process [s]", *wall(checks), "{:.3f}"),
            (f"`check` fig4 in-process, per call [ms] (median of {args.calls})",
             [1000 * x for x in inproc["A"]], [1000 * x for x in inproc["B"]], "{:.2f}"),
            (f"campaign wall per trial [s] ({args.trials} trials x {args.planner})", *wall(camps, args.trials),
             "{:.2f}"),
            ("peak RSS `--help` [MiB]", *mib(helps), "{:.0f}"),
            ("peak RSS `check` [MiB]", *mib(checks), "{:.0f}"),
            ("peak RSS campaign process [MiB]", *mib(camps), "{:.0f}"),
        ]
        print(f"Machine: {cpu_name()}, {os.cpu_count()} CPUs, Python {platform.python_version()}; {t0}; "
              f"load average {load0[0]:.1f} before, {load1[0]:.1f} after")
        commits = (_commit(args.a), _commit(args.b))
        print(f"A = {commits[0]}, B = {commits[1]}; campaign: --trials {args.trials} --planner "
              f"{args.planner} --perception {args.perception} {' '.join(camp_extra + args.campaign_arg)}".rstrip())
        print()
        print(table(rows, (f"A `{commits[0].split()[0]}`", f"B `{commits[1].split()[0]}`")))
        ok = all(s.returncode == 0 for c in camps.values() for s in c)
        differs = False
        if ok:
            pairs = [("A0", "B0")] + ([("A0", "A1"), ("B0", "B1")] if args.campaigns > 1 else [])
            for x, y in pairs:
                diffs = diff_runs(load_records(runs / x), load_records(runs / y), limit=5)
                print(f"Records {x} vs {y} (timings ignored): " + ("same" if not diffs else
                      "DIFFERENT: " + "; ".join(diffs)))
                differs = differs or bool(diffs)
        else:
            print("A campaign failed: " + ", ".join(f"{k}: exit {[s.returncode for s in v]}"
                                                     for k, v in camps.items()))
        return 1 if differs or not ok else 0


if __name__ == "__main__":
    sys.exit(main())
