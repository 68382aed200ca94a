"""Benchmark: loading the rules with many user files (issue #31: 10,000 files took 248 s, outside --solve-timeout).

For each N, N small ``.lp`` files (one fact each) in a temporary folder, given as one ``--rules``
folder: ``RuleSet.load([folder])`` timed in-process (wall and process CPU), then one verifier
check of Fig. 4's plan with those rules. An N above ``rule_sources.MAX_USER_FILES`` is refused in
one line: the time to that refusal is what is timed. ``--before FILE`` also times a ``ruleset.py``
of another commit (``git show 5234f55:agrilogic/solver/ruleset.py > FILE``), imported beside today's
package (same parser, same clingo), for comparison.

Run:  .venv/bin/python benchmarks/bench_rules_loading.py [--sizes 10 100 1000 10000]
          [--lift-bound 2000 4000 10000] [--before FILE --before-sizes 250 500 1000 2000]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import cpu_name  # noqa: E402
from scenes import FIG4_PLAN  # noqa: E402

from agrilogic import AdmissionConfig, RuleSet, Verifier, build_facts, scene_from_json  # noqa: E402
from agrilogic.errors import RulesError  # noqa: E402
from agrilogic.solver.rule_sources import MAX_USER_FILES  # noqa: E402

FIG4 = Path(__file__).resolve().parents[1] / "examples" / "fig4_leaf_occlusion.json"


def _folder(root: Path, n: int) -> Path:
    folder = root / f"rules_{n}"
    folder.mkdir()
    for i in range(n):
        (folder / f"r{i:05d}.lp").write_text(f"% user file {i}\nuser_fact_{i}(1).\n", encoding="utf-8")
    return folder


def _old_loader(path: Path) -> Callable[..., Any]:
    spec = importlib.util.spec_from_file_location("ruleset_before", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["ruleset_before"] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module.RuleSet.load  # type: ignore[no-any-return]


def _lifted(extra: list[Path]) -> RuleSet:
    from agrilogic.solver import rule_sources
    saved = rule_sources.MAX_USER_FILES
    rule_sources.MAX_USER_FILES = 10**9
    try:
        return RuleSet.load(extra)
    finally:
        rule_sources.MAX_USER_FILES = saved


def _timed(load: Callable[..., Any], folder: Path) -> tuple[float, float, Any]:
    w0, c0 = time.perf_counter(), time.process_time()
    try:
        result: Any = load([folder])
    except RulesError as exc:
        result = exc
    return time.perf_counter() - w0, time.process_time() - c0, result


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[10, 100, 1000, 10000])
    ap.add_argument("--before", type=Path, default=None, help="a ruleset.py of another commit to time as well")
    ap.add_argument("--before-sizes", type=int, nargs="*", default=[250, 500, 1000, 2000])
    ap.add_argument("--lift-bound", type=int, nargs="*", default=[], metavar="N",
                    help="also time today's code at these N with MAX_USER_FILES raised past them (in this process "
                         "only): the growth of the loading itself, bound aside")
    args = ap.parse_args()
    facts = build_facts(scene_from_json(json.loads(FIG4.read_text(encoding="utf-8")), str(FIG4)), AdmissionConfig())
    print(f"# rules loading, {cpu_name()}, {platform.machine()} python {platform.python_version()}, "
          f"load {os.getloadavg()[0]:.2f}, MAX_USER_FILES {MAX_USER_FILES}")
    print("| code | user files | load: wall s | load: CPU s | outcome | one check with them: ms |")
    print("|---|---:|---:|---:|---|---:|")
    runs: list[tuple[str, Callable[..., Any], list[int]]] = [("today", RuleSet.load, args.sizes)]
    if args.lift_bound:
        runs.append(("today, bound lifted", _lifted, args.lift_bound))
    if args.before is not None:
        runs.append((f"before ({args.before.name})", _old_loader(args.before), args.before_sizes))
    with tempfile.TemporaryDirectory() as tmp:
        folders: dict[int, Path] = {}
        for label, load, sizes in runs:
            for n in sizes:
                if n not in folders:
                    folders[n] = _folder(Path(tmp), n)
                folder = folders[n]
                wall, cpu, result = _timed(load, folder)
                if isinstance(result, RulesError):
                    outcome, check_ms = f"refused, exit 2: {result.one_line().split(': ', 1)[-1][:40]}...", "–"
                else:
                    outcome = f"loaded {len(result.files)} files"
                    verifier = Verifier(result)
                    t0 = time.perf_counter()
                    verifier.check(facts, FIG4_PLAN)
                    check_ms = f"{(time.perf_counter() - t0) * 1000:.1f}"
                print(f"| {label} | {n:,} | {wall:.3f} | {cpu:.3f} | {outcome} | {check_ms} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
