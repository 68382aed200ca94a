"""The JSON Lines campaign log: one record per trial, checked against the published schema.

The schema is ``agrilogic/schemas/trial.schema.json`` (seed and configs, the
ground-truth and admitted FACT sets, reference labels, every prompt, raw generation,
parse result, violation list and repair, the accepted plan or the failure, feasibility,
execution outcome with safety events and times, per-module latency and peak memory).
:func:`load_campaign` reads a log into :class:`TrialRecord` values for the metrics and
keeps the raw records for the per-trial pages of the HTML report.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import clingo

from agrilogic.errors import InputError
from agrilogic.eval.records.lines import parse_record, read_lines
from agrilogic.eval.records.lines import record_validator as record_validator  # re-exported
from agrilogic.eval.records.lines import trial_schema as trial_schema  # re-exported
from agrilogic.eval.records.record import TrialConsistencyError, TrialRecord
from agrilogic.eval.records.trial_json import TrialJson
from agrilogic.solver.ruleset import RuleSet

#: Record keys that hold wall-clock time or memory (everything else is deterministic).
TIMING_KEYS = frozenset({"timing", "latency_s", "generation_s", "verification_s", "screening_ms",
                         "solve_s", "total_ms", "timings_ms", "wall_s",
                         # a view's render and model times and the second view's total (observe_view.py, second_view.py)
                         "render_s", "perceive_s", "seconds"})


def strip_timing(value: object) -> object:
    """``value`` without the wall-time and memory fields (:data:`TIMING_KEYS`): what must be
    identical between two runs of the same trial."""
    if isinstance(value, dict):
        return {k: strip_timing(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [strip_timing(v) for v in value]
    return value


@dataclass(frozen=True)
class CampaignLog:
    """A campaign's trials: the metric view and the raw JSON records, in file order."""

    path: Path
    records: tuple[TrialRecord, ...]
    raw: tuple[TrialJson, ...]


def truth_target(value: int | None, truth: Mapping[str, str] | None = None) -> str | None:
    """A target id as the ground truth names it: a perceived object's id is mapped through its
    ``gt_id`` (a false detection becomes ``false:ID``, which no reference target equals)."""
    if value is None:
        return None
    return str(value) if truth is None else truth.get(str(value), f"false:{value}")


def truth_ids(raw: TrialJson, where: str = "<record>") -> dict[str, str] | None:
    """Perceived id -> ground-truth id, from the record's perceived graph (None: planned on the truth).

    Raises:
        InputError: the perceived graph is not a scene graph (a hand-edited log: objects that are not
            a list of objects with integer ids).
    """
    predicted = (raw.get("scene") or {}).get("predicted")
    if not predicted:
        return None
    objects = predicted.get("objects", []) if isinstance(predicted, Mapping) else None
    if not isinstance(objects, list) or not all(isinstance(o, Mapping) and isinstance(o.get("id"), int)
                                                and not isinstance(o.get("id"), bool) for o in objects):
        raise InputError(f"{where}:scene.predicted", "not a scene graph (a list of objects with integer ids)")
    return {str(o["id"]): f"false:{o['id']}" if o.get("gt_id") is None else str(o["gt_id"]) for o in objects}


def record_from_json(raw: TrialJson, where: str = "<record>") -> TrialRecord:
    """One schema-valid JSON record -> a :class:`TrialRecord`.

    Raises:
        InputError: the record's fields contradict each other (``where: field: problem``).
    """
    ref, plan, ex, flags = raw["reference"], raw["plan"], raw["execution"], raw["flags"]
    baseline = raw.get("baseline")
    evidence = raw.get("occlusion_evidence") or _evidence_from_facts(raw)
    confidence = raw.get("confidence")  # absent in records of runs without --confidence
    truth = truth_ids(raw, where)  # the planners saw perceived ids; the reference names ground-truth ones
    try:
        return TrialRecord(
            trial_id=str(raw["trial_id"]),
            task_ref=ref["task"],
            task_pred=None if plan is None else plan["task"],
            coop_ref=bool(ref["cooperation"]),
            coop_pred=None if plan is None else bool(plan["cooperation"]),
            target_ref=truth_target(ref["target_id"]),
            target_pred=None if plan is None else truth_target(plan["target_id"], truth),
            psr=flags["psr"], fne=flags["fne"], cas=flags["cas"], hallucination=flags["hallucination"],
            executed=ex["executed"], success=ex["success"], safety_risk=bool(ex["safety_events"]),
            abort_reason=ex["abort_reason"], exec_time_s=ex["exec_time_s"],
            rule_task=None if baseline is None else baseline["task"],
            rule_coop=None if baseline is None else baseline["cooperation"],
            rule_target=None if baseline is None else truth_target(baseline["target_id"], truth),
            occluded_fact_gt=None if evidence is None else evidence["ground_truth"],
            occluded_fact_admitted=None if evidence is None else evidence["admitted"],
            planner=planner_label(raw),
            execution_skipped=bool(ex.get("skipped")),
            reobserve=None if confidence is None else confidence.get("outcome") == "re-observe",
        )
    except TrialConsistencyError as exc:
        raise InputError(f"{where}:{exc.field}", exc.problem) from None


def planner_label(raw: TrialJson) -> str | None:
    """The record's planner label (``config.label``, e.g. ``llm-free``; else ``config.planner``)."""
    cfg = raw.get("config") or {}
    label = cfg.get("label") or cfg.get("planner")
    return None if label is None else str(label)


def _evidence_from_facts(raw: TrialJson) -> dict[str, bool] | None:
    """The occlusion evidence on the decision's target, read off the two FACT sets."""
    plan, ref = raw["plan"], raw["reference"]
    target = plan["target_id"] if plan is not None and plan["cooperation"] else ref["target_id"]
    if target is None:
        return None
    facts = raw["facts"]
    return {"ground_truth": occluded_by_flexible(facts["ground_truth"], target),
            "admitted": occluded_by_flexible(facts["admitted"], target)}


def fact_atom(text: str) -> clingo.Symbol:
    """One FACT atom of a record, parsed as a single ASP term: a record's text never reaches the
    program as text (``a(1). #include "f". b(1)`` matches the schema's pattern, but is no term).

    Raises:
        InputError: the text is not one atom.
    """
    try:
        sym = clingo.parse_term(text, logger=lambda _code, _msg: None)
    except RuntimeError:
        sym = None
    if sym is None or sym.type != clingo.SymbolType.Function or not sym.name:
        raise InputError("campaign record", f"not a FACT atom: {text[:60]!r}")
    return sym


def flexible_occluders(atoms: Sequence[str], rules: RuleSet | None = None) -> frozenset[tuple[int, int]]:
    """Every ``flexible_occluder(I, J)`` (asp/domain.lp) the FACT atoms give: J hides I and must be
    pushed before an approach on I (Eq. 31). ``rules``: the run's rules (default: the packaged ones)."""
    text = "".join(f"{fact_atom(a)}.\n" for a in atoms) + "#show flexible_occluder/2.\n"
    shown = (rules or _packaged_rules()).solve("domain", (), text)
    return frozenset((s.arguments[0].number, s.arguments[1].number) for s in shown if s.name == "flexible_occluder")


def occluded_by_flexible(atoms: Sequence[str], target: int, rules: RuleSet | None = None) -> bool:
    """Whether some object is a flexible occluder of ``target``: the FACT on which a cooperation
    decision rests."""
    return any(i == target for i, _ in flexible_occluders(atoms, rules))


@lru_cache(maxsize=1)
def _packaged_rules() -> RuleSet:
    return RuleSet.load()


def load_campaign(path: str | Path) -> CampaignLog:
    """Read ``trials.jsonl``: one schema-valid record per non-empty line
    (:func:`agrilogic.eval.records.lines.parse_record`, the reader a resume uses too).

    Raises:
        InputError: ``file:line: problem`` for unreadable files, bad JSON, schema
            violations, duplicate trial ids and contradictory records.
    """
    p = Path(path)
    records: list[TrialRecord] = []
    raws: list[TrialJson] = []
    seen: dict[str, int] = {}
    for n, line in read_lines(p):
        where = f"{p}:{n}"
        raw = parse_record(line, where)
        record = record_from_json(raw, where)
        if record.trial_id in seen:
            raise InputError(f"{where}:trial_id",
                             f"duplicate trial id {record.trial_id!r} (first on line {seen[record.trial_id]})")
        seen[record.trial_id] = n
        records.append(record)
        raws.append(raw)
    if not records:
        raise InputError(str(p), "no trial records")
    return CampaignLog(p, tuple(records), tuple(raws))


# -- Duplicates on resume ------------------------------------------------------------
@dataclass(frozen=True)
class Duplicates:
    """The records of a log that repeat an earlier record's trial (same ``(pair, planner)`` or
    trial id), as :func:`split_duplicates` resolved them: the first record of each trial is kept.

    Attributes:
        identical: repeats equal to the kept record apart from the timing fields.
        conflicting: repeats that differ from the kept record (moved aside, never merged).
        trials: the trial ids concerned, in log order.
    """

    identical: tuple[TrialJson, ...] = ()
    conflicting: tuple[TrialJson, ...] = ()
    trials: tuple[str, ...] = ()

    @property
    def count(self) -> int:
        return len(self.identical) + len(self.conflicting)

    def summary(self, aside: str) -> str:
        """One line saying what was found and how it was resolved."""
        shown = ", ".join(self.trials[:5]) + (f" and {len(self.trials) - 5} more" if len(self.trials) > 5 else "")
        return (f"{self.count} duplicate record(s) of {len(self.trials)} trial(s) ({shown}): kept the first "
                f"record of each; {len(self.identical)} identical repeat(s) dropped, "
                f"{len(self.conflicting)} differing repeat(s) moved to {aside}")


def split_duplicates(records: Sequence[TrialJson],
                     key: Callable[[TrialJson], Hashable]) -> tuple[list[TrialJson], Duplicates]:
    """The records with every repeated trial removed (first one kept, log order), and the repeats.

    ``key``: a record's trial key (a campaign's ``record_key``: ``(pair, planner label)``, what a
    resume skips by). A record repeats an earlier one when its key or its ``trial_id`` was seen
    before (the report refuses a log with either repeated).
    """
    key_of = key
    kept: list[TrialJson] = []
    first: dict[tuple[str, Hashable], TrialJson] = {}
    identical: list[TrialJson] = []
    conflicting: list[TrialJson] = []
    trials: list[str] = []
    for r in records:
        keys = (("key", key_of(r)), ("id", str(r.get("trial_id"))))
        earlier = next((first[k] for k in keys if k in first), None)
        if earlier is None:
            kept.append(r)
            first.update((k, r) for k in keys)
            continue
        same = strip_timing(dict(r)) == strip_timing(dict(earlier))
        (identical if same else conflicting).append(r)
        tid = str(earlier.get("trial_id"))
        if tid not in trials:
            trials.append(tid)
    return kept, Duplicates(tuple(identical), tuple(conflicting), tuple(trials))
