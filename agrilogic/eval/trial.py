"""One evaluated trial (Section 4.1) as a checked value, and the two ways to read a campaign.

A :class:`TrialRecord` holds exactly what the paper's Section 4 metrics need: the
expert reference decision, the planner's decision, the logical-validity flags of
Table 4 (PSR, FnE, CAS), the trial-level hallucination flag (HR) and the execution
outcome. The per-trial indicators of Eqs. (34)-(38) are properties of the record, so
every metric in :mod:`agrilogic.eval.metrics` is a count over them.

Two sources give records:

* :func:`load_table`: the plain CSV table people keep for their own field trials
  (columns :data:`COLUMNS`, plus the optional ``rule_task, rule_coop, rule_target``
  of a paired rule-based baseline); every bad cell is an :class:`InputError` naming
  ``file:line:column``.
* :func:`agrilogic.eval.campaign_log.load_campaign`: the JSON Lines records a campaign
  writes, checked against ``agrilogic/schemas/trial.schema.json``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from agrilogic.errors import InputError, UnknownTokenError
from agrilogic.eval.csv_text import read_rows
from agrilogic.ontology import Ontology

AbortReason = Literal["invalid_plan", "infeasible"]
ABORT_REASONS: tuple[str, ...] = ("invalid_plan", "infeasible")

#: The required columns of the per-trial table, in their documented order.
COLUMNS: tuple[str, ...] = (
    "trial_id", "task_ref", "task_pred", "coop_ref", "coop_pred", "target_ref", "target_pred",
    "psr", "fne", "cas", "hallucination", "executed", "success", "safety_risk", "abort_reason",
    "exec_time_s",
)
#: Optional columns: the paired rule-based baseline's decision (Table 10), the planner label
#: (to split a table of several planners), a skipped execution (decision-only trials) and the
#: confidence-aware re-observe outcome (empty: confidence off).
OPTIONAL_COLUMNS: tuple[str, ...] = ("rule_task", "rule_coop", "rule_target", "planner", "execution_skipped",
                                     "reobserve")

#: Object ids are clingo's 32-bit integers (agrilogic.scene.ID_MIN/ID_MAX).
_ID_MIN, _ID_MAX = -(2**31), 2**31 - 1

_TRUE = ("true", "1")
_FALSE = ("false", "0")


class TrialConsistencyError(InputError):
    """A record whose fields contradict each other; ``field`` names the offending one."""

    def __init__(self, where: str, field: str, problem: str) -> None:
        self.field = field
        super().__init__(f"{where}: {field}", problem)


@dataclass(frozen=True)
class TrialRecord:
    """One trial's reference labels, decision, validity flags and outcome.

    Attributes:
        trial_id: unique name of the trial.
        task_ref, coop_ref, target_ref: the expert reference decision d_ref = (tau, c, eta)
            of Eq. (34); ``target_ref`` is None when the reference has no target (idle).
        task_pred, coop_pred, target_pred: the planner's decision d; ``task_pred`` is None
            when planning failed (then ``target_pred`` is None and ``coop_pred`` None or False).
        psr, fne, cas: the logical-validity flags of Table 4.
        hallucination: any generation attempt was evidence-inconsistent (HR, Section 4.2).
        executed: the motion was started on the robot.
        success: the sequence completed and achieved its effect (ASR).
        safety_risk: a safety risk was observed during execution.
        abort_reason: why the trial stopped short: ``invalid_plan`` (the validity gate,
            always before execution) or ``infeasible`` (motion-layer screening); None otherwise.
        exec_time_s: execution time [s]; None when nothing was executed.
        rule_task, rule_coop, rule_target: the paired rule-based baseline's decision
            (Table 10); when ``rule_task`` is None the reference labels stand in for it.
        occluded_fact_gt, occluded_fact_admitted: whether an ``occluded`` FACT with a flexible
            occluder on the decision's target is in the ground-truth / admitted FACT set
            (only campaign records carry these; None otherwise).
        planner: the planner label (``rules``, ``asp``, ``llm-free`` ...); None when not logged.
        execution_skipped: the plan passed screening but was not executed (``--no-execute``);
            then nothing about the execution is known (see :mod:`agrilogic.eval.measured`).
        reobserve: the decision was ``re-observe`` (``--confidence``: it rested on an uncertain
            critical FACT, so no plan was released); False when confidence-aware planning was
            on and the decision was a plan; None when it was off.
    """

    trial_id: str
    task_ref: str
    task_pred: str | None
    coop_ref: bool
    coop_pred: bool | None
    target_ref: str | None
    target_pred: str | None
    psr: bool
    fne: bool
    cas: bool
    hallucination: bool
    executed: bool
    success: bool
    safety_risk: bool
    abort_reason: AbortReason | None
    exec_time_s: float | None
    rule_task: str | None = None
    rule_coop: bool | None = None
    rule_target: str | None = None
    occluded_fact_gt: bool | None = None
    occluded_fact_admitted: bool | None = None
    planner: str | None = None
    execution_skipped: bool = False
    reobserve: bool | None = None

    def __post_init__(self) -> None:
        problem = consistency_problem(self)
        if problem is not None:
            raise TrialConsistencyError(f"trial {self.trial_id!r}", *problem)

    # -- per-trial indicators --------------------------------------------------------
    @property
    def planned(self) -> bool:
        """A plan came out of the planner (``task_pred`` given)."""
        return self.task_pred is not None

    @property
    def planned_cooperation(self) -> bool:
        """The plan asks for cooperative control (a failed plan asks for none)."""
        return self.coop_pred is True

    @property
    def task_agrees(self) -> bool:
        """TPA indicator: tau_i = tau_i^ref."""
        return self.task_pred == self.task_ref

    @property
    def coop_agrees(self) -> bool:
        """CDA indicator: c_i = c_i^ref."""
        return self.planned_cooperation == self.coop_ref

    @property
    def target_agrees(self) -> bool:
        """TSA indicator: eta_i = eta_i^ref (a failed plan never agrees)."""
        return self.planned and self.target_pred == self.target_ref

    @property
    def decision_agrees(self) -> bool:
        """a_i = 1[d_i = d_i^ref], the full decision tuple (Eq. 34)."""
        return self.task_agrees and self.coop_agrees and self.target_agrees

    @property
    def valid_plan(self) -> bool:
        """v_i^plan = 1[PSR and FnE and CAS] (Eq. 35, first line)."""
        return self.psr and self.fne and self.cas

    @property
    def valid_strict(self) -> bool:
        """v_i = 1[PSR and FnE and CAS and not HR] (Eq. 35, second line)."""
        return self.valid_plan and not self.hallucination

    @property
    def successful_and_safe(self) -> bool:
        """e_i: succeeded with no safety risk observed (Section 4.2, VEC)."""
        return self.success and not self.safety_risk

    @property
    def logically_invalid(self) -> bool:
        """An invalid logical plan (Eq. 33): rejected by the validity gate, or failing PSR or CAS."""
        return self.abort_reason == "invalid_plan" or not (self.psr and self.cas)

    @property
    def rule_decision(self) -> tuple[str, bool, str | None]:
        """The rule-based baseline's (task, cooperation, target); the reference when not logged."""
        if self.rule_task is None:
            return (self.task_ref, self.coop_ref, self.target_ref)
        return (self.rule_task, self.rule_coop is True, self.rule_target)

    @property
    def same_action_as_rule(self) -> bool:
        """Same task on the same target as the rule baseline (Table 10; docs/evaluation.md)."""
        rule_task, _, rule_target = self.rule_decision
        return self.task_pred == rule_task and self.planned and self.target_pred == rule_target


def consistency_problem(r: TrialRecord) -> tuple[str, str] | None:
    """The first contradiction between a record's fields, as (field, message), or None."""
    if r.task_pred is None and r.target_pred is not None:
        return "target_pred", "given although task_pred is empty (planning failed)"
    if r.task_pred is None and r.coop_pred is True:
        return "coop_pred", "true although task_pred is empty (planning failed)"
    if r.task_pred is not None and r.coop_pred is None:
        return "coop_pred", "empty although a plan was made (task_pred given)"
    if r.success and not r.executed:
        return "success", "true although executed is false"
    if r.safety_risk and not r.executed:
        return "safety_risk", "true although executed is false"
    if r.success and r.abort_reason is not None:
        return "abort_reason", f"{r.abort_reason!r} although success is true"
    if r.abort_reason == "invalid_plan" and r.executed:
        return "abort_reason", "'invalid_plan' although executed is true (the validity gate runs first)"
    problem = _withheld_problem(r)
    if problem is not None:
        return problem
    if not r.executed and r.abort_reason is None and not (r.execution_skipped or r.reobserve):
        return "abort_reason", ("empty although executed is false (say why: invalid_plan or infeasible, "
                                "or mark execution_skipped / reobserve)")
    if r.executed and not r.planned:
        return "executed", "true although task_pred is empty (nothing to execute)"
    if r.exec_time_s is not None and not (math.isfinite(r.exec_time_s) and r.exec_time_s >= 0):
        return "exec_time_s", f"must be a finite number >= 0, got {r.exec_time_s!r}"
    if r.abort_reason is not None and r.abort_reason not in ABORT_REASONS:
        return "abort_reason", f"must be empty, invalid_plan or infeasible, got {r.abort_reason!r}"
    return None


def _withheld_problem(r: TrialRecord) -> tuple[str, str] | None:
    """Contradictions of a skipped execution (--no-execute) or a re-observe decision."""
    for field, on in (("execution_skipped", r.execution_skipped), ("reobserve", r.reobserve is True)):
        if not on:
            continue
        if r.executed:
            return field, "true although executed is true"
        if r.abort_reason is not None:
            return field, f"true although the trial was aborted ({r.abort_reason})"
    if r.execution_skipped and r.reobserve:
        return "reobserve", "true although execution_skipped is true (a re-observe releases no plan)"
    if r.execution_skipped and not r.planned:
        return "execution_skipped", "true although task_pred is empty (no plan to execute)"
    if r.reobserve and r.planned:
        return "reobserve", "true although task_pred is given (a re-observe decision releases no plan)"
    return None


# ---------------------------------------------------------------------------
# The plain CSV table
# ---------------------------------------------------------------------------
def _bool(cell: str, where: str) -> bool:
    token = cell.strip().lower()
    if token in _TRUE:
        return True
    if token in _FALSE:
        return False
    raise InputError(where, f"expected a boolean (true/false or 1/0), got {cell!r}")


def _opt_bool(cell: str, where: str) -> bool | None:
    return None if not cell.strip() else _bool(cell, where)


def _task(cell: str, where: str, tasks: tuple[str, ...], required: bool) -> str | None:
    token = cell.strip()
    if not token:
        if required:
            raise InputError(where, f"empty (expected one of: {', '.join(tasks)})")
        return None
    if token not in tasks:
        raise UnknownTokenError(where, token, "task", tasks)
    return token


def _time(cell: str, where: str) -> float | None:
    token = cell.strip()
    if not token:
        return None
    try:
        value = float(token)
    except ValueError:
        raise InputError(where, f"expected a time in seconds, got {cell!r}") from None
    if not (math.isfinite(value) and value >= 0):
        raise InputError(where, f"expected a finite time >= 0 s, got {cell!r}")
    return value


def _target(cell: str, where: str) -> str | None:
    """An object id (a 32-bit integer), written back in canonical form; None when empty."""
    token = cell.strip()
    if not token:
        return None
    try:
        value = int(token)
    except ValueError:
        value = None
    if value is None or not _ID_MIN <= value <= _ID_MAX:
        shown = token if len(token) <= 40 else token[:40] + "..."
        raise InputError(where, f"expected an object id (a 32-bit integer) or empty, got {shown!r}")
    return str(value)


def _abort(cell: str, where: str) -> AbortReason | None:
    token = cell.strip()
    if not token:
        return None
    if token not in ABORT_REASONS:
        raise InputError(where, f"expected empty, invalid_plan or infeasible, got {cell!r}")
    return token  # type: ignore[return-value]


def _row(cells: Mapping[str, str], at: str, tasks: tuple[str, ...]) -> TrialRecord:
    def w(col: str) -> str:
        return f"{at}:{col}"

    def text(col: str) -> str | None:
        return cells.get(col, "").strip() or None

    trial_id = text("trial_id")
    if trial_id is None:
        raise InputError(w("trial_id"), "empty (every trial needs an id)")
    values = dict(
        trial_id=trial_id,
        task_ref=_task(cells["task_ref"], w("task_ref"), tasks, required=True),
        task_pred=_task(cells["task_pred"], w("task_pred"), tasks, required=False),
        coop_ref=_bool(cells["coop_ref"], w("coop_ref")),
        coop_pred=_opt_bool(cells["coop_pred"], w("coop_pred")),
        target_ref=_target(cells["target_ref"], w("target_ref")),
        target_pred=_target(cells["target_pred"], w("target_pred")),
        **{c: _bool(cells[c], w(c)) for c in
           ("psr", "fne", "cas", "hallucination", "executed", "success", "safety_risk")},
        abort_reason=_abort(cells["abort_reason"], w("abort_reason")),
        exec_time_s=_time(cells["exec_time_s"], w("exec_time_s")),
        rule_task=_task(cells.get("rule_task", ""), w("rule_task"), tasks, required=False),
        rule_coop=_opt_bool(cells.get("rule_coop", ""), w("rule_coop")),
        rule_target=_target(cells.get("rule_target", ""), w("rule_target")),
        planner=text("planner"),
        execution_skipped=_opt_bool(cells.get("execution_skipped", ""), w("execution_skipped")) is True,
        reobserve=_opt_bool(cells.get("reobserve", ""), w("reobserve")),
    )
    try:
        return TrialRecord(**values)  # type: ignore[arg-type]
    except TrialConsistencyError as exc:
        raise InputError(w(exc.field), exc.problem) from None


def load_table(path: str | Path) -> tuple[TrialRecord, ...]:
    """Read the per-trial CSV table (header row with at least :data:`COLUMNS`).

    Booleans are true/false or 1/0 (any case); ``abort_reason`` is empty, ``invalid_plan``
    or ``infeasible``; ``task_pred``/``target_pred`` are empty when planning failed;
    ``exec_time_s`` is seconds or empty. Unknown extra columns are ignored.

    Target ids are 32-bit integers; the file must be UTF-8 CSV text with no NUL or control
    character and no cell over 1,024 characters (:func:`agrilogic.eval.csv_text.read_rows`).

    Raises:
        InputError: ``file:line:column: problem`` for the first bad cell, missing column,
            short row, duplicate id or contradictory row (e.g. success without execution),
            and ``file:line: problem`` for bytes that are not UTF-8 text or malformed CSV.
    """
    p = Path(path)
    tasks = Ontology.load().tasks
    rows = read_rows(p)
    header = next(rows, (1, None))[1]
    if header is None:
        raise InputError(f"{p}:1", "empty file (expected a header row: " + ",".join(COLUMNS) + ")")
    header = [h.strip() for h in header]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise InputError(f"{p}:1", f"missing column(s) {', '.join(missing)} (expected {','.join(COLUMNS)})")
    dupes = sorted({h for h in header if header.count(h) > 1 and h})
    if dupes:
        raise InputError(f"{p}:1", f"duplicate column(s) {', '.join(dupes)}")
    records: list[TrialRecord] = []
    seen: dict[str, int] = {}
    for line, cells in rows:
        if not any(c.strip() for c in cells):
            continue
        if len(cells) != len(header):
            raise InputError(f"{p}:{line}", f"{len(cells)} cells, expected {len(header)} (one per column)")
        record = _row(dict(zip(header, cells, strict=True)), f"{p}:{line}", tasks)
        if record.trial_id in seen:
            raise InputError(f"{p}:{line}:trial_id",
                             f"duplicate trial id {record.trial_id!r} (first on line {seen[record.trial_id]})")
        seen[record.trial_id] = line
        records.append(record)
    if not records:
        raise InputError(f"{p}:2", "no trials (the table has only a header)")
    return tuple(records)
