"""Compare two campaign runs' ``trials.jsonl`` record by record, ignoring the timing fields.

What a refactor must leave unchanged (issue #30: "the same records (except timings) before and
after"): every field of every record but wall times, per-module latencies, call counts and memory.
Records are paired by ``trial_id`` (a campaign writes one record per trial and planner); the first
differing JSON paths are printed, one per line.

Run:  .venv/bin/python benchmarks/records_diff.py RUN_A RUN_B [--limit 20] [--ignore KEY ...]
      (RUN_A/RUN_B: a campaign ``--out`` folder, or a ``trials.jsonl`` file)
Exit 0 the same, 1 a difference, 2 unusable input.

The script imports nothing from the project, so the same copy compares runs of any two commits.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Iterable, Sequence
from pathlib import Path

#: The keys holding wall time or memory, at any depth: ``agrilogic.eval.records.log.TIMING_KEYS``
#: (commit 9815efc; tests/benchmarks/test_records_diff.py fails when the two differ). ``timing``
#: holds ``total_s`` and the per-module ``latency_s`` / ``calls`` / ``peak_memory_bytes`` /
#: ``rss_bytes``; the simulated ``execution.exec_time_s`` and ``safety_events[].t_s`` are kept
#: (deterministic).
TIMING_KEYS = frozenset({"timing", "latency_s", "generation_s", "verification_s", "screening_ms",
                         "solve_s", "total_ms", "timings_ms", "wall_s",
                         # a view's render and model times and the second view's total (observe_view.py, second_view.py)
                         "render_s", "perceive_s", "seconds"})

LOG_NAME = "trials.jsonl"


class RunError(Exception):
    """A run folder or log that cannot be read as JSON Lines records."""


def strip_keys(value: object, keys: frozenset[str] = TIMING_KEYS) -> object:
    """``value`` without the mapping entries named in ``keys``, at any depth."""
    if isinstance(value, dict):
        return {k: strip_keys(v, keys) for k, v in value.items() if k not in keys}
    if isinstance(value, list):
        return [strip_keys(v, keys) for v in value]
    return value


def _show(value: object) -> str:
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= 80 else text[:77] + "..."


def diff_paths(a: object, b: object, path: str = "$", limit: int = 20) -> list[str]:
    """The JSON paths where ``a`` and ``b`` differ, depth first in key order, at most ``limit``.

    A differing leaf reads ``PATH: A != B``; a key on one side only ``PATH: missing in A|B``.
    ``1`` and ``1.0`` differ (a record that turns an int into a float changed); ``True`` and ``1`` differ.
    """
    out: list[str] = []
    _diff(a, b, path, out, limit)
    return out


def _diff(a: object, b: object, path: str, out: list[str], limit: int) -> None:
    if len(out) >= limit:
        return
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b), key=str):
            sub = f"{path}.{key}"
            if key not in a:
                out.append(f"{sub}: missing in A")
            elif key not in b:
                out.append(f"{sub}: missing in B")
            else:
                _diff(a[key], b[key], sub, out, limit)
            if len(out) >= limit:
                return
    elif isinstance(a, list) and isinstance(b, list):
        for i, (x, y) in enumerate(zip(a, b, strict=False)):
            _diff(x, y, f"{path}[{i}]", out, limit)
            if len(out) >= limit:
                return
        if len(a) != len(b):
            out.append(f"{path}: length {len(a)} != {len(b)}")
    elif type(a) is not type(b) or a != b:
        out.append(f"{path}: {_show(a)} != {_show(b)}")


def load_records(run: Path) -> list[dict[str, object]]:
    """The records of a run folder's ``trials.jsonl`` (or of that file itself), in file order.

    Raises:
        RunError: no such file, a line that is not a JSON object.
    """
    path = run / LOG_NAME if run.is_dir() else run
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise RunError(f"{path}: cannot read ({exc})") from None
    records: list[dict[str, object]] = []
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            rec = json.loads(line)
        except json.JSONDecodeError as exc:
            raise RunError(f"{path}:{n}: not JSON ({exc.msg})") from None
        if not isinstance(rec, dict):
            raise RunError(f"{path}:{n}: not a JSON object")
        records.append(rec)
    return records


def _keyed(records: Sequence[dict[str, object]]) -> dict[str, dict[str, object]] | None:
    """Records by ``trial_id`` when every record has a distinct one, else None (pair by position)."""
    ids = [r.get("trial_id") for r in records]
    if all(isinstance(i, str) for i in ids) and len(set(ids)) == len(ids):
        return {str(r["trial_id"]): r for r in records}
    return None


def diff_runs(a: Sequence[dict[str, object]], b: Sequence[dict[str, object]],
              ignore: Iterable[str] = TIMING_KEYS, limit: int = 20) -> list[str]:
    """The first differences between two runs' records, the ``ignore`` keys stripped; empty: the same.

    Records are paired by ``trial_id`` (so a campaign run with ``--jobs K`` in another order still
    pairs), else by position.
    """
    keys = frozenset(ignore)
    ka, kb = _keyed(a), _keyed(b)
    out: list[str] = []
    if ka is not None and kb is not None:
        for tid in sorted(set(ka) - set(kb)):
            out.append(f"{tid}: missing in B")
        for tid in sorted(set(kb) - set(ka)):
            out.append(f"{tid}: missing in A")
        pairs = [(tid, ka[tid], kb[tid]) for tid in sorted(set(ka) & set(kb))]
    else:
        if len(a) != len(b):
            out.append(f"$: {len(a)} records != {len(b)}")
        pairs = [(f"record[{i}]", x, y) for i, (x, y) in enumerate(zip(a, b, strict=False))]
    for name, x, y in pairs:
        if len(out) >= limit:
            break
        out += diff_paths(strip_keys(x, keys), strip_keys(y, keys), name, limit - len(out))
    return out[:limit]


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="records_diff.py", description=__doc__.splitlines()[0])
    ap.add_argument("run_a", type=Path, help="campaign --out folder (or trials.jsonl) A")
    ap.add_argument("run_b", type=Path, help="campaign --out folder (or trials.jsonl) B")
    ap.add_argument("--limit", type=int, default=20, help="print at most N differences (default 20)")
    ap.add_argument("--ignore", action="append", default=[], metavar="KEY",
                    help="also ignore this key at any depth (repeatable)")
    ap.add_argument("--keep-timings", action="store_true", help="compare the timing fields too")
    args = ap.parse_args(argv)
    try:
        a, b = load_records(args.run_a), load_records(args.run_b)
    except RunError as exc:
        print(f"records_diff.py: error: {exc}", file=sys.stderr)
        return 2
    ignore = set(args.ignore) | (set() if args.keep_timings else set(TIMING_KEYS))
    diffs = diff_runs(a, b, ignore, max(1, args.limit))
    if not diffs:
        print(f"same: {len(a)} records (ignoring {', '.join(sorted(ignore)) or 'nothing'})")
        return 0
    print(f"different ({len(a)} vs {len(b)} records); first differences:")
    for line in diffs:
        print(f"  {line}")
    return 1


if __name__ == "__main__":
    sys.exit(main())
