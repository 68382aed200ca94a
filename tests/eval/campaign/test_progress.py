"""A campaign's progress line: without tqdm, one plain line per finished trial with running metrics."""

from __future__ import annotations

import os
import sys
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from agrilogic.eval.campaign.progress import Progress, RunningMetrics  # noqa: E402
from agrilogic.eval.metrics.section4 import asr, cda, da, v_plan  # noqa: E402
from agrilogic.eval.records.log import record_from_json  # noqa: E402
from agrilogic.eval.records.log_writer import LOG_NAME, TrialLog  # noqa: E402
from agrilogic.eval.records.record import TrialRecord  # noqa: E402


def _trials(serial: Path) -> list[TrialRecord]:
    return [record_from_json(r) for r in TrialLog(serial / LOG_NAME).records()]


def test_progress_without_tqdm_prints_running_metrics(monkeypatch: pytest.MonkeyPatch, serial: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    import builtins

    real = builtins.__import__

    def no_tqdm(name: str, *args: Any, **kwargs: Any) -> Any:
        if name == "tqdm":
            raise ImportError("no tqdm")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_tqdm)
    bar = Progress(6, 0, stream=sys.stdout)
    bar.update(_trials(serial)[:2])
    bar.close()
    out = capsys.readouterr().out
    assert "[2/6]" in out and "rules DA" in out and "asp DA" in out and "ASR" in out


def test_running_rates_are_the_reports_rates(serial: Path) -> None:
    """One definition: the progress line counts what the report's Section 4 metrics count (Eqs. 34-35)."""
    trials = _trials(serial)
    running = RunningMetrics()
    for t in trials:
        running.add(t)
    for label, s in running.stats.items():
        mine = [t for t in trials if t.planner == label]
        assert s["n"] == len(mine)
        for key, metric in (("da", da), ("cda", cda), ("valid", v_plan), ("asr", asr)):
            assert (s[key], s["n"]) == (metric(mine).numerator, metric(mine).denominator), (label, key)


def test_a_perceived_target_counts_by_the_object_it_shows(serial: Path) -> None:
    """Under perception the plan names a perceived id; DA compares the ground-truth object behind it
    (the report's reading), not the raw id."""
    raw = TrialLog(serial / LOG_NAME).records()
    agreeing = next(r for r in raw if r["plan"] is not None and r["plan"]["target_id"] is not None
                    and record_from_json(r).decision_agrees)
    target = int(agreeing["plan"]["target_id"])
    moved = 900 + target  # the same object under another (perceived) id
    predicted = {**agreeing["scene"]["ground_truth"],
                 "objects": [{**o, "id": moved, "gt_id": target} if o["id"] == target else {**o, "gt_id": o["id"]}
                             for o in agreeing["scene"]["ground_truth"]["objects"]]}
    record = {**agreeing, "plan": {**agreeing["plan"], "target_id": moved},
              "scene": {**agreeing["scene"], "predicted": predicted}}
    running = RunningMetrics()
    running.add(record_from_json(record))  # type: ignore[arg-type]
    (s,) = running.stats.values()
    assert s["da"] == 1
