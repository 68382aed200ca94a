"""Benchmark: closed-loop campaign throughput (trials per minute) per planner.

Each planner runs its own campaign (so the time of one planner is not hidden in another's)
on the same trials: the paper's mix, shuffled by the seed, observed at ``--width x --height``,
with the robot arms (gate + tracking) unless ``--arms proxy``. A trial's time covers
everything: canopy generation and rendering, perception, FACTs, the paired rule baseline,
planning with its repairs, the motion gate, the simulated execution and the durable write.
Reported: trials/min, seconds per trial, the mean per-module latency, and the decision and
execution outcome (DA, V_plan, ASR) so a fast planner that fails is visible as such.

Goal (issue 8): 50 trials with the embedded language model in under 10 minutes on 2 cores.

Run:  .venv/bin/python benchmarks/bench_campaign.py [--planners rules,asp,llm] [--trials 50]
      [--llm-trials 50] [--jobs 1] [--arms robot] [--perception gt] [--decoding free]
      [--max-repairs 3] [--max-tokens 512] [--json out.json] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

from machine import cpu_name  # noqa: E402 -- benchmarks/machine.py

from agrilogic.eval.campaign.definition import Campaign  # noqa: E402
from agrilogic.eval.campaign.executors import make_executor  # noqa: E402
from agrilogic.eval.campaign.runner import run_campaign  # noqa: E402
from agrilogic.eval.records.log_writer import LOG_NAME, TrialLog  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig  # noqa: E402

MODULES = ("render", "sgg", "facts", "baseline", "plan", "repair", "verify", "feasibility", "execute")



def planner_spec(name: str, args: argparse.Namespace) -> PlannerSpec:
    if name != "llm":
        return PlannerSpec(name)
    threads = args.llm_threads or max(1, (os.cpu_count() or 2) // 2 // args.jobs)
    return PlannerSpec("llm", args.decoding, {"max_repairs": args.max_repairs, "max_tokens": args.max_tokens,
                                              "n_ctx": args.n_ctx, "n_threads": threads,
                                              "timeout_s": args.llm_timeout, "model_path": args.model})


def summarise(name: str, records: list[dict[str, Any]], wall_s: float) -> dict[str, Any]:
    n = len(records)
    mods: dict[str, float] = {}
    for m in MODULES:
        vals = [r["timing"]["modules"].get(m, {}).get("latency_s", 0.0) for r in records]
        mods[m] = statistics.fmean(vals) if vals else 0.0
    ref_ok = sum(1 for r in records if r["plan"] and r["plan"]["task"] == r["reference"]["task"]
                 and bool(r["plan"]["cooperation"]) == r["reference"]["cooperation"]
                 and r["plan"]["target_id"] == r["reference"]["target_id"])
    valid = sum(1 for r in records if all(r["flags"][k] for k in ("psr", "fne", "cas")))
    success = sum(1 for r in records if r["execution"]["success"])
    peak = max((m.get("peak_memory_bytes") or 0 for r in records for m in r["timing"]["modules"].values()),
               default=0)
    attempts = statistics.fmean(len(r["attempts"]) for r in records) if records else 0.0
    return {"planner": name, "trials": n, "wall_s": wall_s, "trials_per_min": n / wall_s * 60 if wall_s else 0.0,
            "s_per_trial": wall_s / n if n else 0.0, "modules_s": mods, "da": ref_ok, "v_plan": valid,
            "asr": success, "peak_rss_mb": peak / 2**20, "attempts": attempts}


def markdown(report: dict[str, Any]) -> str:
    head = ("| planner | trials | wall [s] | trials/min | s/trial | 50 trials [min] | attempts | "
            + " | ".join(f"{m} [s]" for m in MODULES) + " | DA | V_plan | ASR | peak RSS [MB] |")
    lines = [f"Campaign throughput ({report['machine']}; {report['settings']})", "", head,
             "|" + "---|" * (12 + len(MODULES))]
    for r in report["rows"]:
        n = r["trials"]
        lines.append("| " + " | ".join([
            r["planner"], str(n), f"{r['wall_s']:.1f}", f"{r['trials_per_min']:.2f}", f"{r['s_per_trial']:.2f}",
            f"{50 * r['s_per_trial'] / 60:.1f}", f"{r['attempts']:.2f}",
            *[f"{r['modules_s'][m]:.3f}" for m in MODULES],
            f"{r['da']}/{n}", f"{r['v_plan']}/{n}", f"{r['asr']}/{n}", f"{r['peak_rss_mb']:.0f}"]) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--planners", default="rules,asp,llm")
    p.add_argument("--trials", type=int, default=50, help="trials per solver planner (default 50)")
    p.add_argument("--llm-trials", type=int, default=50, help="trials for the llm planner (default 50)")
    p.add_argument("--mix", default="paper")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--perception", default="gt")
    p.add_argument("--arms", default="robot", choices=("robot", "proxy"))
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=180)
    p.add_argument("--jobs", type=int, default=1)
    p.add_argument("--decoding", default="free", choices=("free", "schema", "facts", "choices"))
    p.add_argument("--max-repairs", type=int, default=3)
    p.add_argument("--max-tokens", type=int, default=512)
    p.add_argument("--n-ctx", type=int, default=8192)
    p.add_argument("--llm-threads", type=int, default=None)
    p.add_argument("--llm-timeout", type=float, default=120.0)
    p.add_argument("--model", default=None)
    p.add_argument("--json", default=None, help="also write the report as JSON here")
    p.add_argument("--keep", default=None, help="keep the run directories under DIR (default: a temp dir)")
    args = p.parse_args(argv)
    root = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="bench_campaign_"))
    trial = TrialConfig(perception=args.perception, mix=args.mix, width=args.width, height=args.height,
                        arms=args.arms)
    rows = []
    try:
        for name in [n.strip() for n in args.planners.split(",") if n.strip()]:
            spec = planner_spec(name, args)
            n = args.llm_trials if name == "llm" else args.trials
            out = root / spec.label
            if out.exists():
                shutil.rmtree(out)
            t0 = time.perf_counter()
            run_campaign(Campaign(n, (spec,), trial, args.seed), out, make_executor("local", args.jobs),
                         progress=sys.stderr.isatty())
            wall = time.perf_counter() - t0
            rows.append(summarise(spec.label, TrialLog(out / LOG_NAME).records(), wall))
            print(f"{spec.label}: {n} trials in {wall:.1f} s ({rows[-1]['trials_per_min']:.2f} trials/min)",
                  file=sys.stderr, flush=True)
    finally:
        if not args.keep:
            shutil.rmtree(root, ignore_errors=True)
    settings = (f"{args.width}x{args.height}, --arms {args.arms}, --perception {args.perception}, --mix {args.mix}, "
                f"--jobs {args.jobs}; llm: embedded model, --decoding {args.decoding}, --max-repairs "
                f"{args.max_repairs}, --max-tokens {args.max_tokens}")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    report = {"machine": f"{cpu_name()}, {os.cpu_count()} cores, load average {load:.1f} at the end",
              "settings": settings, "rows": rows}
    text = markdown(report)
    print(text)
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
