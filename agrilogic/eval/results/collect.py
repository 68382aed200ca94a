"""Collect each results row from its campaign folder: the report, the replay, the run's provenance.

:func:`collect` reads what the campaigns left (it runs nothing but the reports and the
replays, both cached in the campaign folder) and returns one :class:`RowResult` per row;
:mod:`agrilogic.eval.results.markdown` renders them as RESULTS.md.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.eval.records.log import load_campaign
from agrilogic.eval.records.trial_json import TrialJson
from agrilogic.eval.replay.summary import PlannerReplayJson, ReplayJson, replay_run
from agrilogic.eval.report.planner_split import PlannerGroup, split
from agrilogic.eval.report.tables import Report
from agrilogic.eval.report.writer import write_report
from agrilogic.eval.results.rows import InvocationJson, Row, invocations, robot_missing

#: Artefacts copied next to RESULTS.md per row, then every other PNG report.md links (small text and PNG
#: only, each at most MAX_ARTEFACT_BYTES; report.html embeds every trial's image and stays behind).
ARTEFACTS: tuple[str, ...] = ("report.md", "fig7.png", "fig9.png")
#: Largest artefact copied [bytes].
MAX_ARTEFACT_BYTES = 400_000


@dataclass(frozen=True)
class RowResult:
    """One row as the page shows it.

    Attributes:
        row: the row definition.
        status: ``done``, ``partial (k of N)``, ``not run in this session`` or ``skipped: why``.
        report: the row's report (None when nothing ran).
        replay: the replay summary of this planner (``summarise()``'s per-planner part), or None.
        runs: the campaign's logged invocations (command, wall, machine, commit).
        trials_wall_s: the sum of the row's per-trial wall times [s].
        artefacts: files copied next to the page, relative to it.
        raw: the row's raw trial records (the cooperation tables read them).
    """

    row: Row
    status: str
    report: Report | None = None
    replay: PlannerReplayJson | None = None
    runs: tuple[InvocationJson, ...] = ()
    trials_wall_s: float = 0.0
    artefacts: tuple[str, ...] = ()
    raw: tuple[TrialJson, ...] = field(default=(), repr=False, compare=False)

    @property
    def measured(self) -> bool:
        return self.report is not None


def _group(folder: Path, label: str, cache: dict[Path, tuple[PlannerGroup, ...]]) -> PlannerGroup | None:
    if folder not in cache:
        log = folder / "trials.jsonl"
        if not log.is_file():
            cache[folder] = ()
        else:
            campaign = load_campaign(log)
            cache[folder] = split(campaign.records, campaign.raw)
    return next((g for g in cache[folder] if g.label == label), None)


def _replay(folder: Path, row: Row, n: int) -> PlannerReplayJson | None:
    """The row's replay summary, run once per record count (cached as ``replay-LABEL/replay.json``)."""
    target = folder / f"replay-{row.label}"
    cached = target / "replay.json"
    if cached.is_file():
        data: ReplayJson = json.loads(cached.read_text(encoding="utf-8"))  # written below
        part = data.get("planners", {}).get(row.label)
        if part is not None and part.get("flips_n_records") == n and part.get("oracle_run") == row.oracle:
            return part.copy()
    try:
        summary = replay_run(folder, target, oracle=row.oracle, counterfactual=True, planners=[row.label])
    except InputError:
        return None
    part = summary["planners"].get(row.label)
    if part is None:
        return None
    part["flips_n_records"], part["oracle_run"] = n, row.oracle
    write_atomic(cached, json.dumps({**summary, "planners": {row.label: part}}, indent=1) + "\n")
    return part.copy()


def _copy(src_dir: Path, dest_dir: Path, page_dir: Path) -> tuple[str, ...]:
    dest_dir.mkdir(parents=True, exist_ok=True)
    out = []
    pngs = sorted(p.name for p in src_dir.glob("*.png") if p.name not in ARTEFACTS)  # what report.md links
    for name in (*ARTEFACTS, *pngs, "replay.md"):
        src = src_dir / name
        if src.is_file() and src.stat().st_size <= MAX_ARTEFACT_BYTES:
            shutil.copyfile(src, dest_dir / name)
            out.append(str((dest_dir / name).relative_to(page_dir)))
    return tuple(out)


def collect_row(row: Row, out: Path, page_dir: Path, artefact_dir: Path, replay: bool,
                cache: dict[Path, tuple[PlannerGroup, ...]]) -> RowResult:
    """One row from its campaign folder (reports written there, small artefacts copied next to the page)."""
    why = robot_missing(row)
    if why is not None:
        return RowResult(row, f"skipped: {why}")
    folder = out / row.campaign
    runs = tuple(invocations(folder))
    group = _group(folder, row.label, cache)
    failed = f" (last campaign exit {runs[-1].get('exit')})" if runs and runs[-1].get("exit") else ""
    if group is None or not group.trials:
        return RowResult(row, "not run in this session" + failed, runs=runs)
    n = len(group.trials)
    status = "done" if n >= row.trials else f"partial ({n} of {row.trials})" + failed
    source = f"{row.campaign} (planner {row.label})"
    rep_dir = folder / "report" / row.label
    files = write_report(group.trials, rep_dir, source, raw=group.raw, run_dir=folder, plots=True)
    summary = _replay(folder, row, n) if replay else None
    if summary is not None and (folder / f"replay-{row.label}" / "replay.md").is_file():
        shutil.copyfile(folder / f"replay-{row.label}" / "replay.md", rep_dir / "replay.md")
    wall = sum(float((r.get("timing") or {}).get("wall_s") or 0.0) for r in group.raw or ())
    artefacts = _copy(rep_dir, artefact_dir / row.key, page_dir)
    return RowResult(row, status, files.report, summary, runs, wall, artefacts, tuple(group.raw or ()))


def collect(rows: Sequence[Row], out: Path, page: Path, artefact_dir: Path,
            replay: bool = True) -> tuple[RowResult, ...]:
    """Every row's result, in row order."""
    cache: dict[Path, tuple[PlannerGroup, ...]] = {}
    return tuple(collect_row(r, out, page.parent, artefact_dir, replay, cache) for r in rows)
