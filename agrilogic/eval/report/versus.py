"""A run set beside the paper's published numbers (:mod:`agrilogic.eval.metrics.paper`).

A number the run did not measure (an execution metric of a ``--no-execute`` run) is shown
as not measured and neither matches nor fails: :attr:`ComparisonRow.match` is None.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar, cast

from agrilogic.eval.metrics import breakdown
from agrilogic.eval.metrics import section4 as metrics
from agrilogic.eval.metrics.attribution import Attribution, Cause, attribute
from agrilogic.eval.metrics.measured import NotMeasured
from agrilogic.eval.metrics.paper import PUBLISHED, Published
from agrilogic.eval.metrics.rate import Mean, Rate, Trials

Quantity = Rate | Mean | NotMeasured | int | float
T = TypeVar("T")


@dataclass(frozen=True)
class ComparisonRow:
    """One published number, this run's value for it, and whether they agree at the printed precision
    (None: the run did not measure it)."""

    published: Published
    ours: str
    match: bool | None


def _once(memo: dict[str, object] | None, name: str, make: Callable[[], T]) -> T:
    """``make()``, computed once per ``memo`` (each is a pass over every trial)."""
    if memo is None:
        return make()
    if name not in memo:
        memo[name] = make()
    return memo[name]  # type: ignore[return-value]  # memo[name] is what make() gave: a T


def resolve(key: str, trials: Trials, attribution: Attribution | None = None,
            memo: dict[str, object] | None = None) -> Quantity:
    """This run's value for a :class:`Published` key.

    ``memo``: a dict shared by the calls on the same trials, so that each table is computed once
    (without it every key recomputes its table: quadratic in practice, 81 keys).

    Raises:
        KeyError: an unknown key.
    """
    att = attribution or _once(memo, "attribution", lambda: attribute(trials))
    kind, _, rest = key.partition(":")
    if not rest:
        return _once(memo, "all", lambda: metrics.compute_all(trials))[key]
    if kind == "mix":
        return sum(1 for t in trials if (t.coop_ref if rest == "coop" else t.task_ref == rest))
    if kind == "table8":
        task, col = rest.split(":")
        row = next((r for r in _once(memo, "by_task", lambda: breakdown.by_task(trials)) if r.task == task), None)
        if row is None:
            return Rate(0, 0) if col != "n" else 0
        return row.n if col == "n" else row.rates[col]
    if kind == "table9":
        if rest == "agreement":
            return att.agreement.numerator
        flip_kind, cause = rest.split(":")
        kinds = [k for k in att.table if flip_kind in (k, "all")]
        if cause == "n":
            return sum(1 for f in att.flips if f.kind in kinds)
        return sum(att.table[k][cast(Cause, cause)] for k in kinds)
    if kind == "flips":
        if rest.startswith("task:"):
            return att.by_task.get(rest[len("task:"):], Rate(0, 0))
        return {"perception": att.perception, "hallucinated": att.flips_hallucinated,
                "grounded": att.flips_grounded, "oracle": att.oracle_bound}[rest]
    if kind == "fisher" and rest == "p":
        return att.fisher.p_value
    if kind == "table10":
        rc = _once(memo, "rule", lambda: breakdown.rule_comparison(trials))
        return {"same": rc.same, "different": rc.different, "same_exec": rc.same_asr,
                "different_valid": rc.different_valid_plan}[rest]
    if kind == "table11":
        cell = _once(memo, "outcomes", lambda: breakdown.outcomes(trials))[rest]
        return cell if isinstance(cell, NotMeasured) else cell.numerator
    raise KeyError(key)


def _number(printed: str) -> tuple[float, int]:
    m = re.search(r"-?\d+(?:\.(\d+))?", printed)
    if m is None:
        raise ValueError(f"no number in {printed!r}")
    return float(m.group(0)), len(m.group(1) or "")


def render(value: Quantity, unit: str) -> str:
    """A value in the style its published counterpart is printed in."""
    if isinstance(value, Rate):
        return value.as_percent() if unit == "percent" else str(value)
    if isinstance(value, Mean | NotMeasured):
        return str(value)
    if isinstance(value, float):
        return f"{value:.3f}"
    return str(value)


def matches(pub: Published, value: Rate | Mean | int | float) -> bool:
    """Whether ``value`` reproduces ``pub``: equal counts where the paper prints them, else equal when
    rounded to the printed decimals."""
    if pub.numerator is not None and pub.denominator is not None:
        return isinstance(value, Rate) and (value.numerator, value.denominator) == (pub.numerator, pub.denominator)
    number, decimals = _number(pub.printed)
    if isinstance(value, Rate):
        x = value.percent if pub.unit == "percent" else value.rate
    elif isinstance(value, Mean):
        x = value.mean_s
    else:
        x = float(value)
    return x == x and f"{x:.{decimals}f}" == f"{number:.{decimals}f}"  # x == x: not NaN


def compare(trials: Trials, memo: dict[str, object] | None = None) -> tuple[ComparisonRow, ...]:
    """Every published number beside this run's, in the paper's order.

    ``memo``: tables already computed on these trials (keys ``all``, ``by_task``, ``rule``,
    ``outcomes``, ``attribution``), reused instead of recomputed.
    """
    memo = {} if memo is None else memo
    rows = []
    for pub in PUBLISHED:
        value = resolve(pub.key, trials, memo=memo)
        match = None if isinstance(value, NotMeasured) else matches(pub, value)
        rows.append(ComparisonRow(pub, render(value, pub.unit), match))
    return tuple(rows)


def matched(rows: tuple[ComparisonRow, ...]) -> Rate:
    """How many published numbers the run reproduces, of those it measured."""
    measured = [r for r in rows if r.match is not None]
    return Rate(sum(1 for r in measured if r.match), len(measured))
