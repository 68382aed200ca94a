"""Issue #14's closed-loop numbers from a campaign folder (reads trials.jsonl and the report).

Per planner: the paper's metrics from ``agrilogic report --json`` (FnE, DA, TPA, CDA, TSA,
ASR, successful-and-safe; their definitions are docs/evaluation.md's), plus what the
report does not count: how often the reference decision passed the motion gate (Section
4.2 feasibility, agrilogic/sim/labels.py), how many trials were re-drawn (any reason / for
an infeasible reference), how many were kept at a parked cart stop (agrilogic/sim/placement.py;
with the stops tried over all trials), reference-cooperative trials executed with a push, mirrored arm
roles, and fall-backs (trials whose plan came after a gate rejection and a re-plan; the
rules baseline does not re-plan, an llm repair counts too).

Usage: python benchmarks/bench_coop.py RUN_DIR
"""

from __future__ import annotations

import collections
import json
import subprocess
import sys
from pathlib import Path


def main() -> None:
    run = Path(sys.argv[1])
    recs = [json.loads(line) for line in (run / "trials.jsonl").open(encoding="utf-8")]
    rep = json.loads(subprocess.run([sys.executable, "-m", "agrilogic", "report", str(run),
                                     "--json", "--no-plots"], check=True, capture_output=True,
                                    text=True).stdout)
    print("| planner | N | ref. gate-feasible (kept / without a re-draw for it) | "
          "re-drawn (any / infeasible ref.) | placed (stops tried) | FnE | DA | "
          "TPA | CDA | TSA | coop. ref. executed with a push | ASR | SS | mirrored | fall-backs |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    if "planners" in rep:
        per = [(p, rep["by_planner"][p]["metrics"]) for p in rep["planners"]]
    else:  # a one-planner run: the report is that planner's
        per = [(recs[0]["config"]["label"], rep["metrics"])]
    for planner, m in per:
        rs = [r for r in recs if r["config"]["label"] == planner]
        n = len(rs)
        feas = sum(r["reference"].get("feasible") is True for r in rs)
        # feasible in the first canopy drawn for it (default stop or parked): no re-draw
        # was needed for an infeasible reference
        first = sum(r["reference"].get("feasible") is True
                    and r["reference"].get("redraws_infeasible", 0) == 0 for r in rs)
        redrawn = sum(r["reference"].get("redraws", 0) > 0 for r in rs)
        red_inf = sum(r["reference"].get("redraws_infeasible", 0) > 0 for r in rs)
        placed = sum(r["reference"].get("placement") is not None for r in rs)
        stops = sum(int(r["reference"].get("placements_tried", 0)) for r in rs)
        coop = [r for r in rs if r["reference"]["cooperation"]]
        pushed = sum(bool(r["execution"].get("executed")) and any(
            a["primitive"] == "push" for a in r["execution"].get("actions", [])) for r in coop)
        mirrored = sum(bool(r["execution"].get("mirrored")) for r in rs)
        # a fall-back: the planner's first decision was rejected by the gate and it re-planned
        falls = sum(len(r.get("attempts") or []) > 1 and r["plan"] is not None for r in rs)

        def rate(key: str, m: dict = m) -> str:
            x = m[key]
            return f"{x['rate']:.2f} ({x['numerator']}/{x['denominator']})"

        print(f"| {planner} | {n} | {feas}/{n} / {first}/{n} | {redrawn} / {red_inf} | "
              f"{placed} ({stops}) | {rate('fne')} | "
              f"{rate('da')} | {rate('tpa')} | {rate('cda')} | {rate('tsa')} | {pushed}/{len(coop)} | "
              f"{rate('asr')} | {rate('ss')} | {mirrored} | {falls} |")
    outcomes = collections.Counter((r["config"]["label"], r["execution"].get("outcome")
                                    or r["execution"].get("abort_reason")) for r in recs)
    print("\noutcomes:", dict(sorted(outcomes.items(), key=str)))
    codes = collections.Counter((r["config"]["label"], v["code"]) for r in recs
                                for v in r["feasibility"].get("violations", [])
                                if v.get("severity") == "error")
    print("gate errors of the final plans:", dict(sorted(codes.items())))


if __name__ == "__main__":
    main()
