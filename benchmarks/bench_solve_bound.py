"""Benchmark: what the --solve-timeout bound costs normal planning (asp plan and check latency).

Each grounding and solve runs on the bound's worker thread (agrilogic/solver/solve_bound.py); with
``solve_timeout_s=None`` the same calls run directly, as before the bound existed. The two are
timed interleaved (A, B, A, B ...) on the same FACT sets, in-process, rules loaded once each.
Run:  .venv/bin/python benchmarks/bench_solve_bound.py [--repeats 30] [--sizes 10 100 1000]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import cpu_name  # noqa: E402
from scenes import FIG4_PLAN, synthetic_scene  # noqa: E402

from agrilogic import AdmissionConfig, RuleSet, Verifier, build_facts, scene_from_json  # noqa: E402
from agrilogic.planners.asp import AspPlanner  # noqa: E402
from agrilogic.solver.solve_bound import DEFAULT_SOLVE_TIMEOUT_S  # noqa: E402


def paired(a: Callable[[], object], b: Callable[[], object], repeats: int,
           clock: Callable[[], float] = time.perf_counter) -> tuple[float, float]:
    """Median ms of ``a`` and of ``b`` on ``clock``, timed alternately."""
    ta: list[float] = []
    tb: list[float] = []
    for _ in range(repeats):
        for fn, out in ((a, ta), (b, tb)):
            t0 = clock()
            fn()
            out.append((clock() - t0) * 1000.0)
    return statistics.median(ta), statistics.median(tb)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--sizes", type=int, nargs="*", default=[10, 100, 1000])
    ap.add_argument("--cpu", action="store_true",
                    help="time process CPU (all threads, the watchdog's included) instead of the wall clock: "
                         "steadier on a loaded machine")
    args = ap.parse_args()
    clock = time.process_time if args.cpu else time.perf_counter
    plain = RuleSet.load(solve_timeout_s=None)
    bound = RuleSet.load()
    v_plain, v_bound = Verifier(plain), Verifier(bound)
    p_plain, p_bound = AspPlanner(plain, v_plain), AspPlanner(bound, v_bound)
    clock = "CPU" if args.cpu else "wall"
    print(f"# --solve-timeout overhead (median {clock} ms, A/B interleaved), {cpu_name()}, {platform.machine()} "
          f"python {platform.python_version()}, load {os.getloadavg()[0]:.2f}, bound {DEFAULT_SOLVE_TIMEOUT_S:g} s")
    print("| objects | relations | asp plan, unbounded | asp plan, bounded | ratio | check, unbounded | "
          "check, bounded | ratio |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    for n in args.sizes:
        facts = build_facts(scene_from_json(synthetic_scene(n, n)), AdmissionConfig(k_rel=10 * n))
        assert p_bound.plan(facts).accepted and p_plain.plan(facts).accepted
        reps = args.repeats if n <= 100 else max(3, args.repeats // 5)
        pa, pb = paired(lambda f=facts: p_plain.plan(f), lambda f=facts: p_bound.plan(f), reps, clock)
        ca, cb = paired(lambda f=facts: v_plain.check(f, FIG4_PLAN), lambda f=facts: v_bound.check(f, FIG4_PLAN),
                        reps * 3, clock)
        print(f"| {n} | {len(facts.relations)} | {pa:.2f} | {pb:.2f} | {pb / pa:.3f} | {ca:.2f} | {cb:.2f} | "
              f"{cb / ca:.3f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
