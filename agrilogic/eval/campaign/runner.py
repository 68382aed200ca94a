"""A closed-loop evaluation campaign run: N trials x planners -> ``RUN_DIR/trials.jsonl``.

The trials and options are a :class:`~agrilogic.eval.campaign.definition.Campaign`. Every planner
runs on the same trial (same scene, same admitted FACTs): the records ``t0003-rules`` and
``t0003-llm-free`` are paired.

Resumable. Each record is appended as one line with a single ``write`` followed by flush and
fsync, so a killed campaign leaves at most one torn last line; on start that line is cut off
and every ``(pair id, planner)`` already in the log is skipped. ``campaign.json`` holds the
options that define the trials; resuming with different ones is refused (planners may be
added, and the trial count raised, on a later run).
A log that repeats a trial (the same ``(pair id, planner)`` or trial id twice, e.g. two logs
concatenated) is resolved on resume: the first record of each trial is kept, identical
repeats are dropped and differing ones moved to ``trials.duplicates.jsonl``; the run says so.

When the campaign ends the log is rewritten sorted by trial and planner (atomically: a
temporary file, fsync, rename), so serial and parallel runs give the same file apart from
the timing fields; with several planners, ``RUN_DIR/planners/LABEL/trials.jsonl`` holds each
planner's records alone, a convenience copy (``agrilogic report RUN_DIR`` itself reports every
planner in its own section, and ``--planner LABEL`` one of them).
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TextIO

import fastjsonschema

from agrilogic.errors import InputError
from agrilogic.eval.campaign.definition import CONFIG_NAME, Campaign, check_campaign, plan_trials
from agrilogic.eval.campaign.executors import Executor, SerialExecutor, Work
from agrilogic.eval.campaign.progress import Progress
from agrilogic.eval.campaign.resume import check_records, check_run_config
from agrilogic.eval.campaign.run_lock import run_lock
from agrilogic.eval.records.labels import file_label
from agrilogic.eval.records.lines import schema_checked
from agrilogic.eval.records.log import Duplicates, record_from_json, split_duplicates
from agrilogic.eval.records.log_writer import DUPLICATES_NAME, LOG_NAME, TrialLog, record_key, write_json
from agrilogic.eval.records.record import TrialRecord
from agrilogic.eval.records.trial_json import TrialJson

PLANNERS_DIR = "planners"


@dataclass(frozen=True)
class CampaignResult:
    out: Path
    log: Path
    written: int
    skipped: int
    total: int
    labels: tuple[str, ...]
    seconds: float
    repaired_bytes: int = 0
    views: tuple[Path, ...] = ()
    duplicates: str = ""  # how a resume resolved repeated records ("" when there were none)

    @property
    def trials_per_min(self) -> float:
        return self.written / self.seconds * 60 if self.seconds > 0 else float("nan")


def validate_record(record: Mapping[str, object]) -> tuple[TrialJson, TrialRecord]:
    """The record against the published schema and the report's consistency rules: a runner bug
    must not reach the log. Returns the record, typed (:func:`agrilogic.eval.records.lines.schema_checked`),
    and its :class:`TrialRecord` (what the running rates of the progress line count)."""
    try:
        checked = schema_checked(record)
    except fastjsonschema.JsonSchemaException as exc:
        raise AssertionError(f"{record.get('trial_id')}: the runner wrote a record off the schema: {exc}") from None
    return checked, record_from_json(checked, str(checked.get("trial_id")))


def run_campaign(campaign: Campaign, out: str | Path, executor: Executor | None = None, progress: bool = True,
                 stream: TextIO | None = None, limit: int | None = None) -> CampaignResult:
    """Run (or continue) ``campaign`` into ``out``; returns what was written.

    ``limit``: stop after this many trials (tests and benchmarks; a later run continues).
    """
    t0 = time.perf_counter()
    check_campaign(campaign)
    root = Path(out)
    try:
        root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(str(root), f"cannot create the run directory ({exc.strerror})") from None
    with run_lock(root):
        return _run_locked(campaign, root, t0, executor, progress, stream, limit)


def _run_locked(campaign: Campaign, root: Path, t0: float, executor: Executor | None, progress: bool,
                stream: TextIO | None, limit: int | None) -> CampaignResult:
    log = TrialLog(root / LOG_NAME)
    log.refuse_link()
    merged = check_run_config(root, campaign)
    repaired = log.repair()
    existing, duplicates = resolve_duplicates(log, root)
    check_records(existing, campaign, merged, root)
    write_json(root / CONFIG_NAME, merged)
    done = {record_key(r) for r in existing}
    specs = plan_trials(campaign.trials, campaign.trial.mix, campaign.seed)
    work: list[Work] = []
    for spec in specs:
        missing = tuple(p for p in campaign.planners if (spec.pair_id, p.label) not in done)
        if missing:
            work.append(Work(spec, campaign.trial, missing, str(root)))
    if limit is not None:
        work = work[:limit]
    total = len(specs) * len(campaign.planners)
    skipped = sum(1 for s in specs for p in campaign.planners if (s.pair_id, p.label) in done)
    bar = Progress(total, skipped, enabled=progress, stream=stream)
    bar.add_existing(record_from_json(r, str(r.get("trial_id"))) for r in existing if record_key(r) in
                     {(s.pair_id, p.label) for s in specs for p in campaign.planners})
    executor = executor or SerialExecutor()
    written = 0
    try:
        for _item, records in executor.run(work):
            checked = []
            for record in records:
                typed, trial = validate_record(record)
                log.append(typed)  # serialised once, here
                checked.append(trial)
                written += 1
            bar.update(checked)
    except KeyboardInterrupt:  # Ctrl-C, SIGTERM or SIGHUP: stop the workers now, not after their trials
        if hasattr(executor, "stop"):
            executor.stop()
        raise
    finally:
        bar.close()
        executor.close()
    views = finish_log(root, merged)
    return CampaignResult(root, log.path, written, skipped, total, tuple(p.label for p in campaign.planners),
                          time.perf_counter() - t0, repaired, views,
                          duplicates.summary(str(root / DUPLICATES_NAME)) if duplicates.count else "")


def resolve_duplicates(log: TrialLog, root: Path) -> tuple[list[TrialJson], Duplicates]:
    """Drop repeated records from the log before a resume (they would survive the final sort, and
    the report refuses a log with a repeated trial): the first record of each trial stays; a
    repeat that differs from it is first appended to ``DUPLICATES_NAME``, then the log is
    rewritten atomically, so a crash in between loses nothing."""
    records = log.records()
    kept, duplicates = split_duplicates(records, record_key)
    if duplicates.count:
        aside = TrialLog(root / DUPLICATES_NAME)
        for r in duplicates.conflicting:
            aside.append(r)
        log.rewrite(kept)
    return [r.copy() for r in kept], duplicates


def finish_log(root: Path, merged: Mapping[str, Any]) -> tuple[Path, ...]:
    """Sort the log by trial and planner; with several planners write one view per planner."""
    log = TrialLog(root / LOG_NAME)
    records = log.records()
    order = {p["label"]: k for k, p in enumerate(merged.get("planners", []))}

    def key(r: TrialJson) -> tuple[int, int, str]:
        pair, label = record_key(r)
        return (int(r.get("config", {}).get("index", 0)), order.get(label, len(order)), pair)

    records.sort(key=key)
    log.rewrite(records)
    labels = sorted({record_key(r)[1] for r in records}, key=lambda lab: order.get(lab, len(order)))
    views = []
    if len(labels) > 1:
        for label in labels:
            mine = []
            for r in records:
                if record_key(r)[1] != label:
                    continue
                view = r.copy()
                scene = (view.get("scene") or {}).copy()
                if scene.get("image"):
                    scene["image"] = f"../../{scene['image']}"
                view["scene"] = scene
                mine.append(view)
            path = root / PLANNERS_DIR / file_label(label) / LOG_NAME  # a log's label is data, not a path
            log.rewrite(mine, path)
            views.append(path)
    return tuple(views)
