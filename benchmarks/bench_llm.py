"""Benchmark: the language-model planner per decision, per decoding mode, on the example scenes.

For every (mode, scene) decision it reports attempts/repairs, tokens out, generation time,
tokens/s, verification time and the decision time, then replays *the same* attempts with raw
llama.cpp (``Llama.create_completion`` on the same prompt tokens, grammar, seed and token count)
in the same run, so the planner's loop overhead is measured side by side.  The KV cache is reset
before the planner and before the replay, so both start from the same state.  Planner and
replay alternate ``--repeats`` times and the fastest of each is kept: on a shared 2-core machine
a single timing swings by 2x, the minimum does not (seeds are fixed, so every repeat generates
the same tokens; the report says whether they did).

Goals (issue 3): verification < 1 % of decision time; planner loop <= 5 % slower than raw
llama.cpp generating the same tokens.  Also: median decision time and trial-level
hallucination rate per mode.

Run:  .venv/bin/python benchmarks/bench_llm.py [--modes free,schema,facts] [--threads 1]
      [--model PATH.gguf] [--max-repairs 3] [--max-tokens 160] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from machine import cpu_name  # noqa: E402 -- benchmarks/machine.py

from agrilogic.facts import build_facts
from agrilogic.planners.llm import LlamaCppBackend, LLMOptions, LLMPlanner
from agrilogic.planners.llm.backend import TOP_K
from agrilogic.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]



def raw_replay(backend: LlamaCppBackend, attempts: list[dict[str, Any]], grammar: Any,
               options: LLMOptions) -> tuple[float, bool]:
    """Raw llama.cpp generating the same tokens as the planner's attempts: (seconds, same text)."""
    backend.llm.reset()
    total, same = 0.0, True
    for k, attempt in enumerate(attempts):
        if attempt["tokens_out"] == 0:
            continue
        start = time.perf_counter()
        tokens = backend.prompt_tokens(attempt["prompt"])
        out = backend.llm.create_completion(
            tokens, max_tokens=attempt["tokens_out"], temperature=options.temperature,
            top_p=options.top_p, top_k=TOP_K, min_p=0.0, repeat_penalty=1.0,
            seed=options.seed + k, grammar=grammar,
        )
        total += time.perf_counter() - start
        same = same and out["choices"][0]["text"] == attempt["raw"]
    return total, same


def run(args: argparse.Namespace) -> dict[str, Any]:
    backend = LlamaCppBackend(args.model, n_threads=args.threads, timeout_s=args.timeout_s)
    scenes = sorted(p for p in (ROOT / "examples").glob("*.json")
                    if not p.name.endswith(".plan.json")
                    and (not args.scenes or p.stem in args.scenes.split(",")))
    rows: list[dict[str, Any]] = []
    # Warm-up, untimed: the first generation of a process pays for page faults on the weights
    # and on llama-cpp-python's logits buffer (n_batch x 262k floats); whichever side ran first
    # would be charged for it.
    backend.llm.create_completion("Greenhouse", max_tokens=16, seed=args.seed)
    for mode in args.modes.split(","):
        options = LLMOptions(decoding=mode, max_repairs=args.max_repairs,
                             max_tokens=args.max_tokens, seed=args.seed)
        planner = LLMPlanner(options, backend=backend)
        for path in scenes:
            facts = build_facts(load_scene(path))
            grammar_text = planner_grammar(planner, facts)
            grammar = backend.grammar(grammar_text) if grammar_text else None
            decisions, raws, same = [], [], True
            out: dict[str, Any] = {}
            for _ in range(args.repeats):
                backend.llm.reset()
                start = time.perf_counter()
                result = planner.plan(facts).to_json()
                decision = time.perf_counter() - start
                if out and [a["raw"] for a in result["attempts"]] != [a["raw"] for a in out["attempts"]]:
                    same = False
                if not out or decision < min(decisions):
                    out = result
                decisions.append(decision)
                raw_s, same_raw = raw_replay(backend, result["attempts"], grammar, options)
                raws.append(raw_s)
                same = same and same_raw
            decision_s, raw_s = min(decisions), min(raws)
            attempts = out["attempts"]
            gen_s = sum(a["generation_s"] for a in attempts)
            ver_s = sum(a["verification_s"] for a in attempts)
            tokens = sum(a["tokens_out"] for a in attempts)
            rows.append({
                "mode": mode, "scene": path.stem, "attempts": len(attempts),
                "repairs": out["repairs"], "accepted": out["plan"] is not None,
                "hallucination": out["hallucination"], "tokens_out": tokens,
                "generation_s": gen_s, "tokens_per_s": tokens / gen_s if gen_s else 0.0,
                "verification_s": ver_s, "decision_s": decision_s, "raw_s": raw_s,
                "same_tokens": same,
            })
            r = rows[-1]
            print(f"{mode:6} {path.stem:22} attempts {r['attempts']} accepted {r['accepted']!s:5} "
                  f"halluc {r['hallucination']!s:5} {tokens:4d} tok {gen_s:6.2f} s gen "
                  f"{r['tokens_per_s']:5.1f} tok/s verify {ver_s * 1000:6.1f} ms "
                  f"decision {decision_s:6.2f} s raw {raw_s:6.2f} s same={same}",
                  file=sys.stderr, flush=True)
            if args.json:  # partial results survive an interrupted run
                report = {"machine": machine(args), "model": str(backend.model_path), "rows": rows}
                Path(args.json).write_text(json.dumps(report, indent=1))
    return {"machine": machine(args), "model": str(backend.model_path), "rows": rows}


def planner_grammar(planner: LLMPlanner, facts: Any) -> str | None:
    from agrilogic.planners.llm.grammar import build_grammar, ontology_vocabulary

    grammar = build_grammar(planner.options.decoding, planner.schema, facts.object_ids,
                            ontology_vocabulary(planner.ontology))
    return grammar.text if grammar else None


def machine(args: argparse.Namespace) -> str:
    import llama_cpp

    return (f"{platform.machine()}, {os.cpu_count()} cores ({cpu_name()}), no GPU, "
            f"{args.threads} llama.cpp thread(s), llama-cpp-python {llama_cpp.__version__}, "
            f"Python {platform.python_version()}")


def markdown(report: dict[str, Any]) -> str:
    rows = report["rows"]
    lines = [
        f"Model: `{Path(report['model']).name}` (embedded Gemma 3 270M base, Q4_K_M) · "
        f"Machine: {report['machine']}",
        "",
        "| mode | scene | attempts | accepted | halluc. | tokens out | gen [s] | tok/s | "
        "verify [ms] | verify share | decision [s] | raw llama.cpp [s] | overhead |",
        "|---|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['mode']} | {r['scene']} | {r['attempts']} | {'yes' if r['accepted'] else 'no'} "
            f"| {'yes' if r['hallucination'] else 'no'} | {r['tokens_out']} "
            f"| {r['generation_s']:.2f} | {r['tokens_per_s']:.1f} | {r['verification_s'] * 1000:.1f} "
            f"| {100 * r['verification_s'] / r['decision_s']:.2f} % | {r['decision_s']:.2f} "
            f"| {r['raw_s']:.2f} | {100 * (r['decision_s'] / r['raw_s'] - 1):+.1f} % |"
        )
    lines += [
        "",
        "| mode | decisions | accepted | hallucination rate | median decision [s] | "
        "tok/s | verification share | loop overhead vs raw | same tokens |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for mode in dict.fromkeys(r["mode"] for r in rows):
        sel = [r for r in rows if r["mode"] == mode]
        dec = sum(r["decision_s"] for r in sel)
        raw = sum(r["raw_s"] for r in sel)
        gen = sum(r["generation_s"] for r in sel)
        lines.append(
            f"| {mode} | {len(sel)} | {sum(r['accepted'] for r in sel)} "
            f"| {sum(r['hallucination'] for r in sel) / len(sel):.2f} "
            f"| {statistics.median(r['decision_s'] for r in sel):.2f} "
            f"| {sum(r['tokens_out'] for r in sel) / gen:.1f} "
            f"| {100 * sum(r['verification_s'] for r in sel) / dec:.2f} % "
            f"| {100 * (dec / raw - 1):+.1f} % | {'all' if all(r['same_tokens'] for r in sel) else 'no'} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--modes", default="free,schema,facts")
    p.add_argument("--scenes", default="", help="comma-separated example names (default: all)")
    p.add_argument("--model", default=None, help="GGUF (default: the embedded Gemma 3 270M)")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--repeats", type=int, default=2, help="planner/raw pairs; fastest kept")
    p.add_argument("--max-repairs", type=int, default=3)
    p.add_argument("--max-tokens", type=int, default=160)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--timeout-s", type=float, default=300.0)
    p.add_argument("--json", default=None, help="also write the raw rows here")
    args = p.parse_args(argv)
    report = run(args)
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1))
    print(markdown(report))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
