"""The closed loop on a single-shot campaign's own trials, where it can differ (docs/sim.md "The closed loop").

A trial whose plan has no push runs the same under both protocols (no push, no look, and the two
success rules agree on an approach alone), so this re-runs with ``--loop closed`` only the trials of
``SINGLE_RUN`` whose executed plan has a push or whose reference is cooperative (the same
:class:`TrialSpec`, planner and options), copies every other record, and writes ``OUT/trials.jsonl``
(resumable: trials already in it are kept). ``--check N`` also re-runs the first N copied trials
and fails when one differs from its copy apart from the protocol fields and timing.

``--push-direction D`` also sets the gate's push geometry (e.g. ``ranked``) for the re-run trials,
``--at-max-pushes A`` what the loop does at ``--max-pushes`` (``stop`` | ``approach``).

``--skip-redraws``: each re-run trial draws its canopy variant recorded in SINGLE_RUN first; the
variants the campaign drew and rejected before it are not drawn again (their ``draws`` entries in
the new record say ``skipped``). The kept canopy, its cart stop and everything after are the same
(a variant is drawn from the trial's seed and its number alone); it saves the re-draws' rendering,
most of a cooperative trial's time on `dense_unripe_occluded`. ``--only ID[,ID]``: re-run only
those trials (the others are neither run nor copied).

Usage: python benchmarks/closed_loop_pairs.py SINGLE_RUN OUT [--max-pushes N] [--check N] [--push-direction D]
       [--at-max-pushes A] [--skip-redraws] [--only ID[,ID]]
"""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

import agrilogic.eval.trial.observe as observe_module
from agrilogic.eval.campaign.definition import CONFIG_NAME
from agrilogic.eval.campaign.resume import read_config
from agrilogic.eval.records.log import strip_timing
from agrilogic.eval.trial.run import run_trial
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig, TrialSpec

PROTOCOL_FIELDS = ("loop", "max_pushes", "success_rule")


def _needs_closed(r: dict[str, Any]) -> bool:
    plan = r.get("plan") or {}
    return bool(r["reference"]["cooperation"]) or any(a.get("primitive") == "push" for a in plan.get("actions") or [])


def _without_protocol(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _without_protocol(v) for k, v in value.items() if k not in PROTOCOL_FIELDS}
    if isinstance(value, list):
        return [_without_protocol(v) for v in value]
    return value


def _closed_config(single: Path, max_pushes: int) -> tuple[TrialConfig, dict[str, PlannerSpec]]:
    cfg = read_config(single / CONFIG_NAME)
    trial = dict(cfg["trial"])
    for key in ("constants", "rules"):
        trial[key] = tuple(trial.get(key) or ())
    if trial.get("tool_tilts_deg") is not None:
        trial["tool_tilts_deg"] = tuple(trial["tool_tilts_deg"])
    trial.pop("gates", None)
    fields = {f.name for f in dataclasses.fields(TrialConfig)}
    tc = TrialConfig(**{k: v for k, v in trial.items() if k in fields})
    planners = {p["label"]: PlannerSpec(p["planner"], p.get("decoding"), p.get("llm") or {}) for p in cfg["planners"]}
    return dataclasses.replace(tc, loop="closed", max_pushes=max_pushes), planners


class _Skipped:
    """A canopy variant the campaign rejected before the recorded one, not drawn again (--skip-redraws)."""

    labels = {"task": "skipped", "cooperation": False}

    def close(self) -> None:
        pass


def _skip_redraws_to(variant: int) -> None:
    """observe() builds variants 0, 1, ...: the ones before ``variant`` become :class:`_Skipped`."""
    build = _BUILD_SCENE

    def wrapped(seed: int, scenario: str, width: int, height: int, v: int, **kw: Any) -> Any:
        return _Skipped() if v < variant else build(seed, scenario, width, height, v, **kw)

    observe_module.build_scene = wrapped  # type: ignore[assignment]


_BUILD_SCENE = observe_module.build_scene


def main(argv: list[str]) -> int:
    single, out = Path(argv[0]), Path(argv[1])
    max_pushes = int(argv[argv.index("--max-pushes") + 1]) if "--max-pushes" in argv else 3
    check = int(argv[argv.index("--check") + 1]) if "--check" in argv else 0
    tc, planners = _closed_config(single, max_pushes)
    if "--push-direction" in argv:
        tc = dataclasses.replace(tc, push_direction=argv[argv.index("--push-direction") + 1])
    if "--at-max-pushes" in argv:
        tc = dataclasses.replace(tc, at_max_pushes=argv[argv.index("--at-max-pushes") + 1])
    only = set(argv[argv.index("--only") + 1].split(",")) if "--only" in argv else None
    out.mkdir(parents=True, exist_ok=True)
    log = out / "trials.jsonl"
    done = {json.loads(x)["trial_id"] for x in log.read_text().splitlines() if x.strip()} if log.exists() else set()
    records = [json.loads(x) for x in (single / "trials.jsonl").read_text().splitlines() if x.strip()]
    checked = 0
    for r in records:
        copy = not _needs_closed(r)
        if only is not None and (copy or r["trial_id"] not in only):
            continue
        if r["trial_id"] in done and not (copy and checked < check):
            continue
        c = r["config"]
        if copy and checked >= check:
            with log.open("a", encoding="utf-8") as fh:
                fh.write(json.dumps(r, sort_keys=True) + "\n")
            continue
        spec = TrialSpec(int(c["index"]), str(c["pair"]), int(r["seed"]), str(c["scenario"]))
        _skip_redraws_to(int(c.get("variant") or 0) if "--skip-redraws" in argv else 0)
        new = run_trial(spec, tc, [planners[c["label"]]], out)[0]
        if copy:  # --check: a trial without a push must give its copied record
            checked += 1
            same = _without_protocol(strip_timing(new)) == _without_protocol(strip_timing(r))
            print(f"check {r['trial_id']}: {'same' if same else 'DIFFERENT'}", flush=True)
            if not same:
                return 1
            if r["trial_id"] in done:
                continue
            new = r
        with log.open("a", encoding="utf-8") as fh:
            fh.write(json.dumps(new, sort_keys=True) + "\n")
        ex = new["execution"]
        print(f"{new['trial_id']}: {ex.get('outcome')} {len(ex.get('pushes') or [])} push(es), "
              f"end {(ex.get('loop') or {}).get('end')}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
