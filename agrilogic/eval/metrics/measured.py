"""What a run did not measure: execution metrics of a decision-only (``--no-execute``) run.

A campaign run with ``--no-execute`` stops after the motion screening, so nothing about the
execution was observed: ASR, successful-and-safe, UEPR, execution times and the metrics built
on e_i (VEC, ARI, P(v and e)) have no value. The report shows them as
:class:`NotMeasured` ("not measured (--no-execute)", JSON ``null`` with the reason) instead of
as zeros. The decision metrics (PSR ... HR, DA, VF-DA, the attribution) need no execution and
are computed as usual; VF-DA (Eq. 36) is over v_i and a_i only, so it stays measured.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

from agrilogic.eval.records.record import TrialRecord

#: Why execution metrics are missing when trials were only screened.
NO_EXECUTE = "--no-execute"
#: Every :func:`agrilogic.eval.metrics.section4.compute_all` key that needs an observed execution.
EXECUTION_KEYS: tuple[str, ...] = (
    "asr", "ss", "uepr", "time_coop", "time_noncoop",
    "vec_strict", "vec_plan", "ari_strict", "ari_plan", "p_ve_strict", "p_ve_plan",
)


@dataclass(frozen=True)
class NotMeasured:
    """A metric the run could not measure, and why (e.g. ``--no-execute``).

    ``unit`` says what it stands in for: a ``rate`` (numerator/denominator) or a ``mean``
    time [s]; its JSON has that shape's keys set to null, plus ``reason``.
    """

    reason: str
    unit: Literal["rate", "mean"] = "rate"

    def __str__(self) -> str:
        return f"not measured ({self.reason})"

    def as_percent(self) -> str:
        """Same text as :meth:`__str__` (the percent style of Tables 7, 8 and 13)."""
        return str(self)

    def to_json(self) -> dict[str, float | int | str | None]:
        keys = ("numerator", "denominator", "rate") if self.unit == "rate" else ("total_s", "count", "mean_s")
        out: dict[str, float | int | str | None] = dict.fromkeys(keys)
        out["reason"] = str(self)
        return out


def execution_reason(trials: Sequence[TrialRecord]) -> str | None:
    """Why the execution metrics of ``trials`` cannot be computed, or None when they can.

    One trial whose execution was skipped is enough: every execution metric counts over
    all trials (or all executed ones), and a skipped trial's outcome is unknown.
    """
    return NO_EXECUTE if any(t.execution_skipped for t in trials) else None


def not_measured(key: str, reason: str) -> NotMeasured:
    """The stand-in for metric ``key`` (a mean for the execution times, else a rate)."""
    return NotMeasured(reason, "mean" if key.startswith("time_") else "rate")
