"""Benchmark: solver planning and explanation latency for 10/100/1000 objects (as many relations).

Goals (issue: solver-backed planning): asp planning <= 50 ms median and explanation
<= 100 ms median at 100 objects / 100 relations.
Run:  .venv/bin/python benchmarks/bench_solver.py [--repeats 20] [--sizes 10 100 1000]
Each timed call is in-process, on a FACT set built once; the RuleSet is loaded once.
"explain" = the human explanation of the candidate; "minimal" = explain --minimal;
"fix" = explain --fix; the candidate is an invalid plan (wrong order, no cooperation).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from scenes import synthetic_scene  # noqa: E402

from agrilogic import AdmissionConfig, RuleSet, Verifier, build_facts, explain, scene_from_json  # noqa: E402
from agrilogic.diagnose import Diagnoser  # noqa: E402
from agrilogic.planners.asp import AspPlanner  # noqa: E402

BAD_PLAN = {
    "task": "harvest", "target_id": 1, "cooperation": True,
    "actions": [{"primitive": "approach", "arm": "primary", "object_id": 1},
                {"primitive": "push", "arm": "secondary", "object_id": 2}],
}


def _median_ms(fn, repeats: int) -> float:
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append((time.perf_counter() - t0) * 1000.0)
    return statistics.median(samples)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    ap.add_argument("--sizes", type=int, nargs="*", default=[10, 100, 1000])
    args = ap.parse_args()
    rules = RuleSet.load()
    verifier = Verifier(rules)
    planner = AspPlanner(rules, verifier)
    diag = Diagnoser(rules)
    print(f"# solver latency (median ms), {platform.machine()} python {platform.python_version()}")
    print("| objects | relations | asp plan | explain | explain --minimal | explain --fix |")
    print("|---:|---:|---:|---:|---:|---:|")
    for n in args.sizes:
        facts = build_facts(scene_from_json(synthetic_scene(n, n)), AdmissionConfig(k_rel=10 * n))
        assert planner.plan(facts).accepted
        reps = args.repeats if n <= 100 else max(3, args.repeats // 5)
        t_plan = _median_ms(lambda f=facts: planner.plan(f), reps)
        t_explain = _median_ms(lambda f=facts: explain(verifier, f, BAD_PLAN), reps)
        t_min = _median_ms(lambda f=facts: diag.minimal_core(f, BAD_PLAN), reps)
        t_fix = _median_ms(lambda f=facts: diag.nearest_fix(f, BAD_PLAN), reps)
        print(f"| {n} | {len(facts.relations)} | {t_plan:.1f} | {t_explain:.1f} | {t_min:.1f} | {t_fix:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
