"""Benchmark: in-process ``check`` latency for scenes of 10/100/1000 objects with as many relations.

Goal (issue: the auditable core): <= 5 ms median at 100 objects / 100 relations, linear growth.
Run:  .venv/bin/python benchmarks/bench_check.py [--repeats 200]
The FACT set is built once per scene (as in a repair loop); each timed call is
one full ``Verifier.check`` (schema + clingo ground + solve + messages).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from scenes import FIG4_PLAN, synthetic_scene  # noqa: E402

from agrilogic import AdmissionConfig, Verifier, build_facts, scene_from_json  # noqa: E402


def _median_ms(fn, repeats: int) -> tuple[float, float, float]:
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append((time.perf_counter() - t0) * 1000.0)
    samples.sort()
    return samples[0], statistics.median(samples), samples[int(0.9 * (len(samples) - 1))]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=200)
    ap.add_argument("--sizes", type=int, nargs="*", default=[10, 100, 1000])
    args = ap.parse_args()
    verifier = Verifier()
    print(f"# check latency, {platform.machine()} {platform.processor() or ''} python {platform.python_version()}")
    print("| objects | relations | FACT atoms | min ms | median ms | p90 ms | median / median@first |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    base = None
    for n in args.sizes:
        facts = build_facts(scene_from_json(synthetic_scene(n, n)), AdmissionConfig(k_rel=10 * n))
        result = verifier.check(facts, FIG4_PLAN)
        assert result.valid, result.to_json()
        repeats = max(10, args.repeats * 100 // max(n, 100))
        lo, med, p90 = _median_ms(lambda f=facts: verifier.check(f, FIG4_PLAN), repeats)
        base = base or med
        row = (n, len(facts.relations), len(facts.atoms()),
               f"{lo:.2f}", f"{med:.2f}", f"{p90:.2f}", f"{med / base:.1f}")
        print("| " + " | ".join(str(x) for x in row) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
