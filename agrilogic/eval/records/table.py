"""The plain per-trial CSV table: the record format people keep for their own field trials.

The columns are :data:`COLUMNS`, plus the optional :data:`OPTIONAL_COLUMNS` (``rule_task,
rule_coop, rule_target`` of a paired rule-based baseline, the planner label, a skipped
execution, a re-observe). :func:`load_table` reads the file as bounded text
(:func:`agrilogic.eval.records.csv_text.read_rows`) and every bad cell is an
:class:`~agrilogic.errors.InputError` naming ``file:line:column``; each row becomes a checked
:class:`~agrilogic.eval.records.record.TrialRecord`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

from agrilogic.errors import InputError, UnknownTokenError
from agrilogic.eval.records.csv_text import read_rows
from agrilogic.eval.records.record import ABORT_REASONS, AbortReason, TrialConsistencyError, TrialRecord
from agrilogic.ontology import Ontology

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
    character and no cell over 1,024 characters (:func:`agrilogic.eval.records.csv_text.read_rows`).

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
