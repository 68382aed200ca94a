"""A campaign's progress: tqdm when installed, else one plain line per finished trial, with the
running DA, CDA, V_plan and ASR of every planner.

The running rates count the :class:`~agrilogic.eval.records.record.TrialRecord` that the runner built
when it checked the record (:func:`agrilogic.eval.campaign.runner.validate_record`): the indicators
of Eqs. (34)-(35) and ASR as the report computes them, so a perceived target is compared by the
ground-truth object it shows, as in the report.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Sequence
from typing import Protocol, TextIO

from agrilogic.eval.records.record import TrialRecord


class _Bar(Protocol):
    """What is used of a tqdm bar (tqdm ships no types)."""

    def set_postfix_str(self, s: str = "", refresh: bool = True) -> None: ...

    def update(self, n: int = 1) -> bool | None: ...

    def close(self) -> None: ...


class RunningMetrics:
    """Per planner: decisions agreeing with the reference (DA), cooperation (CDA), V_plan, ASR."""

    def __init__(self) -> None:
        self.stats: dict[str, dict[str, int]] = {}

    def add(self, record: TrialRecord) -> None:
        label = record.planner or "?"
        s = self.stats.setdefault(label, {"n": 0, "da": 0, "cda": 0, "valid": 0, "asr": 0})
        s["n"] += 1
        s["cda"] += record.coop_agrees
        s["da"] += record.decision_agrees
        s["valid"] += record.valid_plan
        s["asr"] += record.success

    def text(self) -> str:
        return " | ".join(f"{label} DA {s['da']}/{s['n']} CDA {s['cda']}/{s['n']} V {s['valid']}/{s['n']} "
                          f"ASR {s['asr']}/{s['n']}" for label, s in self.stats.items())


class Progress:
    """tqdm when installed (and enabled), else one plain line per finished trial."""

    def __init__(self, total: int, done: int, enabled: bool = True, stream: TextIO | None = None) -> None:
        self.total, self.done, self.enabled = total, done, enabled
        self.stream = stream or sys.stderr
        self.metrics = RunningMetrics()
        self._bar: _Bar | None = None
        self._t0 = time.perf_counter()
        if enabled:
            try:  # tqdm is optional (the eval extra): imported only when the bar is on
                from tqdm import tqdm
            except ImportError:
                self._bar = None
            else:
                self._bar = tqdm(total=total, initial=done, unit="rec", file=self.stream, dynamic_ncols=True,
                                 desc="campaign")

    def add_existing(self, records: Iterable[TrialRecord]) -> None:
        for r in records:
            self.metrics.add(r)

    def update(self, records: Sequence[TrialRecord]) -> None:
        for r in records:
            self.metrics.add(r)
        self.done += len(records)
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.set_postfix_str(self.metrics.text(), refresh=False)
            self._bar.update(len(records))
        else:
            rate = self.done / max(1e-9, time.perf_counter() - self._t0) * 60
            print(f"campaign [{self.done}/{self.total}] {rate:.1f} rec/min  {self.metrics.text()}",
                  file=self.stream, flush=True)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
