"""Why a campaign's canopies were re-drawn and its cart stops refused (issue #14).

Reads a campaign's ``trials.jsonl`` (the records' ``reference.draws``, written since
2026-12-17: every canopy variant drawn, why it was not kept, and each cart stop tried for it
with its reason; agrilogic/eval/trial/observe.py) and prints, per scenario, how many draws
were not kept and why, and how the cart stops ended, split by the side the row moved to
(dy > 0: towards the robot's left). One planner's records are read (the first label in the
file), since every planner of a trial shares its scene.

    python benchmarks/redraw_reasons.py runs/i14-rby1i-s2
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
from pathlib import Path


def _kind(why: str) -> str:
    """A reason without its details: the scenario it became, or the gate's codes."""
    if why.startswith("another scenario"):
        return "another scenario"
    return why.replace("the first candidate fails the gate: ", "gate: ") or "kept"


def _side(dy_m: float) -> str:
    return "left" if dy_m > 0.005 else "right" if dy_m < -0.005 else "in place"


def tally(records: list[dict]) -> tuple[dict, dict, int]:
    """(draws, stops, trials): draws[scenario][reason] counts the variants not kept;
    stops[scenario][(side, reason)] the cart stops, kept ones included."""
    draws: dict = collections.defaultdict(collections.Counter)
    stops: dict = collections.defaultdict(collections.Counter)
    label = records[0]["config"]["label"]
    trials = 0
    for r in records:
        if r["config"]["label"] != label:
            continue
        trials += 1
        scenario = r["config"]["scenario"]
        for d in r["reference"]["draws"]:
            if d["why"]:
                draws[scenario][_kind(d["why"])] += 1
            for s in d["stops"]:
                stops[scenario][(_side(float(s["dy_m"])), "kept" if s["kept"] else _kind(s["why"]))] += 1
    return draws, stops, trials


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run", type=Path, help="a campaign folder (trials.jsonl)")
    args = ap.parse_args(argv)
    path = args.run / "trials.jsonl"
    try:
        records = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
        if not records:
            raise ValueError(f"{path}: no trial records")
        if any("draws" not in r["reference"] for r in records):
            raise ValueError(f"{path}: records without reference.draws (written before 2026-12-17)")
        draws, stops, trials = tally(records)
    except (OSError, ValueError, KeyError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{path}: {trials} trials ({records[0]['config']['label']} records)\n")
    print("| scenario | draws not kept, why | cart stops: row moved left | moved right | in place |")
    print("|---|---|---|---|---|")
    for scenario in sorted(set(draws) | set(stops)):
        def cell(side: str, sc: str = scenario) -> str:
            items = sorted(((n, why) for (s, why), n in stops[sc].items() if s == side), reverse=True)
            return "; ".join(f"{n} {why}" for n, why in items) or "–"

        why = "; ".join(f"{n} {k}" for k, n in draws[scenario].most_common()) or "–"
        print(f"| `{scenario}` | {why} | {cell('left')} | {cell('right')} | {cell('in place')} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
