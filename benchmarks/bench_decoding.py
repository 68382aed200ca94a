"""Benchmark: the four decoding modes of the LLM planner on the same scenes.

For each example scene and each mode (free, schema, facts, choices), one decision with the
embedded Gemma 3 270M (or --model): whether a verified plan came out, the trial-level
hallucination flag, agreement of the decision (task, target, cooperation) with the rule
baseline (Algorithm 1) and with the solver planner, and the decision time. Same settings for
every mode. Run:  .venv/bin/python benchmarks/bench_decoding.py [--scenes a,b] [--max-repairs 1]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from pathlib import Path

from agrilogic import RuleSet, Verifier, build_facts, load_scene
from agrilogic.planners.asp import AspPlanner
from agrilogic.planners.base import LanguageModelExtras
from agrilogic.planners.llm.llama_backend import LlamaCppBackend
from agrilogic.planners.llm.planner import LLMOptions, LLMPlanner
from agrilogic.planners.rules import RulePlanner

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
DEFAULT_SCENES = "fig4_leaf_occlusion,harvest_rigid_stem,prune_foliage,thin_cluster,idle_nothing"


def _decision(plan: dict | None) -> tuple | None:
    return None if plan is None else (plan["task"], plan["target_id"], plan["cooperation"])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default=DEFAULT_SCENES)
    ap.add_argument("--modes", default="free,schema,facts,choices")
    ap.add_argument("--model", default=None)
    ap.add_argument("--max-repairs", type=int, default=1)
    ap.add_argument("--max-tokens", type=int, default=160)
    args = ap.parse_args()
    rules = RuleSet.load()
    verifier = Verifier(rules)
    backend = LlamaCppBackend(args.model, n_threads=1)
    rows: dict[str, list[tuple]] = {}
    for name in args.scenes.split(","):
        facts = build_facts(load_scene(EXAMPLES / f"{name}.json"))
        ref_rules = _decision(RulePlanner(rules, verifier).plan(facts).plan_json)
        ref_asp = _decision(AspPlanner(rules, verifier).plan(facts).plan_json)
        for mode in args.modes.split(","):
            options = LLMOptions(decoding=mode, max_repairs=args.max_repairs, max_tokens=args.max_tokens)
            planner = LLMPlanner(options, backend=backend, verifier=verifier)
            t0 = time.perf_counter()
            result = planner.plan(facts)
            elapsed = time.perf_counter() - t0
            got = _decision(result.plan_json)
            rows.setdefault(mode, []).append(
                (result.accepted, bool(result.hallucination), got == ref_rules, got == ref_asp,
                 elapsed, len(result.extras.attempts) if isinstance(result.extras, LanguageModelExtras) else 0))
            print(f"# {name:<22} {mode:<8} accepted={result.accepted!s:<5} halluc={result.hallucination!s:<5} "
                  f"decision={got} rules={ref_rules} {elapsed:.1f}s", file=sys.stderr, flush=True)
    n = len(args.scenes.split(","))
    print(f"# decoding modes, {platform.machine()}, model {backend.model_path}, {n} scenes, "
          f"max_repairs={args.max_repairs}, max_tokens={args.max_tokens}")
    print("| mode | verified plan | hallucination | agrees with rule baseline | agrees with asp planner "
          "| median decision s | mean attempts |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for mode, r in rows.items():
        k = len(r)
        cnt = [sum(x[i] for x in r) for i in range(4)]
        med = statistics.median(x[4] for x in r)
        att = sum(x[5] for x in r) / k
        print(f"| {mode} | {cnt[0]}/{k} | {cnt[1]}/{k} | {cnt[2]}/{k} | {cnt[3]}/{k} | {med:.1f} | {att:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
