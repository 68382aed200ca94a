"""Benchmark: ``agrilogic report --table`` time against the number of rows (goal: linear; 100k rows < 30 s).

The table is ``examples/trials_paper.csv`` (50 trials consistent with the paper's counts)
repeated with fresh trial ids to the requested size, so every metric, the cooperation-flip
attribution and its Fisher test see N/50 copies of the paper's trials. Each size runs the
real command (``python -m agrilogic report --table T --out D --no-plots``) in a subprocess,
so the time includes interpreter start, reading, metrics, tables and writing the report; the
CPU time (user + sys of the child) is the figure to compare on a loaded machine.
Run:  .venv/bin/python benchmarks/bench_report.py [--rows 5000 20000 100000] [--plots]
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import cpu_name  # noqa: E402

PAPER = ROOT / "examples" / "trials_paper.csv"


def write_table(path: Path, rows: int) -> None:
    with PAPER.open(newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        header = list(reader.fieldnames or [])
        base = list(reader)
    with path.open("w", newline="", encoding="utf-8") as out:
        writer = csv.DictWriter(out, fieldnames=header)
        writer.writeheader()
        for k in range(rows):
            row = dict(base[k % len(base)])
            row["trial_id"] = f"{row['trial_id']}-{k // len(base):05d}"
            writer.writerow(row)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", type=int, nargs="*", default=[5000, 20000, 100000])
    ap.add_argument("--plots", action="store_true", help="also draw the PNG plots (default: --no-plots)")
    args = ap.parse_args()
    print(f"# report --table (wall s, one run each), {cpu_name()}, {platform.machine()} "
          f"python {platform.python_version()}, load {os.getloadavg()[0]:.2f}")
    print("| rows | wall s | CPU s (user+sys) | CPU s per 1k rows |")
    print("|---:|---:|---:|---:|")
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.rows:
            table = Path(tmp) / f"trials_{n}.csv"
            write_table(table, n)
            out = Path(tmp) / f"r{n}"
            cmd = [sys.executable, "-m", "agrilogic", "report", "--table", str(table), "--out", str(out)]
            if not args.plots:
                cmd.append("--no-plots")
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
            wall = time.perf_counter() - t0
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
            if res.returncode != 0:
                print(f"rows {n}: exit {res.returncode}: {res.stderr.strip()[-300:]}", file=sys.stderr)
                return 1
            print(f"| {n} | {wall:.2f} | {cpu:.2f} | {cpu / n * 1000:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
