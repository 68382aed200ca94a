"""Split a run's trials by planner, so a multi-planner campaign is never reported mixed.

A campaign with several planners (``--planner rules,asp``, ``--decoding`` modes) logs every
planner's record of a trial in the same ``trials.jsonl``; each record names its planner
label (``config.label``: ``rules``, ``asp``, ``llm-free`` ...). A plain table can carry the
optional ``planner`` column. :func:`split` groups the trials by that label in the order the
labels first appear; :func:`select` keeps the requested labels and refuses an unknown one
in one line.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from agrilogic.errors import InputError
from agrilogic.eval.records.labels import shown
from agrilogic.eval.records.record import TrialRecord
from agrilogic.eval.records.trial_json import TrialJson


@dataclass(frozen=True)
class PlannerGroup:
    """One planner's trials (``label`` None: the trials name no planner) and their raw records."""

    label: str | None
    trials: tuple[TrialRecord, ...]
    raw: tuple[TrialJson, ...] | None

    @property
    def name(self) -> str:
        return self.label or "all trials"


def split(trials: Sequence[TrialRecord], raw: Sequence[TrialJson] | None = None) -> tuple[PlannerGroup, ...]:
    """The trials grouped by planner label, in first-appearance order (one group when unlabelled).

    Raises:
        ValueError: ``raw`` is given but does not pair up with ``trials``.
    """
    if raw is not None and len(raw) != len(trials):
        raise ValueError(f"{len(trials)} trials but {len(raw)} raw records")
    order: dict[str | None, list[int]] = {}
    for k, t in enumerate(trials):
        order.setdefault(t.planner, []).append(k)
    return tuple(PlannerGroup(label, tuple(trials[k] for k in idx),
                              None if raw is None else tuple(raw[k] for k in idx))
                 for label, idx in order.items())


def labels(groups: Sequence[PlannerGroup]) -> tuple[str, ...]:
    """The planner labels present (unlabelled trials have none)."""
    return tuple(g.label for g in groups if g.label is not None)


def parse_names(values: Sequence[str] | None) -> tuple[str, ...]:
    """``--planner`` values (repeatable, or comma-separated) as distinct labels in order."""
    names: list[str] = []
    for item in values or ():
        names.extend(n.strip() for n in item.split(",") if n.strip())
    return tuple(dict.fromkeys(names))


def select(groups: Sequence[PlannerGroup], names: Sequence[str], where: str) -> tuple[PlannerGroup, ...]:
    """The groups named in ``names``, in the order given.

    Raises:
        InputError: a name that is not a planner label of the run (the message lists them).
    """
    present = labels(groups)
    by_label = {g.label: g for g in groups}
    for name in names:
        if name not in by_label:
            have = f"this run has: {', '.join(shown(p) for p in present)}" if present else "its trials name no planner"
            raise InputError("--planner", f"no planner {name!r} in {where} ({have})")
    return tuple(by_label[name] for name in names)
