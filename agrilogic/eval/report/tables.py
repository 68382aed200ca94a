"""The report's tables as plain values (built once, rendered as Markdown and as HTML).

Every rate cell carries its counts ("0.82 (41/50)"); :func:`build_tables` lays the
paper's Tables 5, 7, 8, 9, 10, 11 and 13 out over a run, and the side-by-side
comparison with the published numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from agrilogic.eval.metrics import breakdown
from agrilogic.eval.metrics import section4 as metrics
from agrilogic.eval.metrics.attribution import CAUSES, KINDS, Attribution, attribute
from agrilogic.eval.metrics.measured import NotMeasured, execution_reason
from agrilogic.eval.metrics.rate import Rate, Trials, Value
from agrilogic.eval.metrics.sgg_recall import SggRecall, score_records
from agrilogic.eval.records.trial_json import TrialJson
from agrilogic.eval.report.versus import ComparisonRow, compare, matched


@dataclass(frozen=True)
class Table:
    """A titled table of text cells, with an optional note under it."""

    key: str
    title: str
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    note: str = ""


@dataclass(frozen=True)
class Report:
    """Everything the report shows, computed once from the trials.

    ``not_measured``: why the execution metrics are missing (``--no-execute``), else None.
    ``sgg``: the admitted relations' recall (campaign records only; None for a plain table).
    """

    source: str
    n: int
    values: dict[str, Value]
    strata: tuple[breakdown.StratumRow, ...]
    attribution: Attribution
    outcomes: dict[str, breakdown.Cell]
    rule: breakdown.RuleComparison
    comparison: tuple[ComparisonRow, ...]
    not_measured: str | None = None
    sgg: SggRecall | None = None


def build_report(trials: Trials, source: str, raw: Sequence[TrialJson] | None = None) -> Report:
    """Compute every metric and table of the report (``raw``: the campaign's JSON records, for the
    scene-graph recall)."""
    memo: dict[str, Any] = {"all": metrics.compute_all(trials), "by_task": breakdown.by_task(trials),
                            "attribution": attribute(trials), "outcomes": breakdown.outcomes(trials),
                            "rule": breakdown.rule_comparison(trials)}  # each computed once, shared
    return Report(source, len(trials), memo["all"], memo["by_task"], memo["attribution"], memo["outcomes"],
                  memo["rule"], compare(trials, memo), execution_reason(trials),
                  None if raw is None else score_records(raw))


def value_of(r: Report, key: str) -> Rate | NotMeasured:
    """The Rate behind a metric key, or its NotMeasured stand-in (the time keys are Means)."""
    value = r.values[key]
    if not isinstance(value, Rate | NotMeasured):
        raise KeyError(f"{key} is not a rate")
    return value


def rate_of(r: Report, key: str) -> Rate:
    """The Rate behind a metric key (KeyError for the time keys and for what was not measured)."""
    value = r.values[key]
    if not isinstance(value, Rate):
        raise KeyError(f"{key} is not a rate" + (f" ({value})" if isinstance(value, NotMeasured) else ""))
    return value


def _table5(r: Report) -> Table:
    labels = metrics.labels()
    v = r.values
    rows = [(labels[k], str(v[k])) for k, _, _ in metrics.SIMPLE]
    rows.insert(11, ("Execution time, cooperative / non-cooperative plans",
                     f"{v['time_coop']} / {v['time_noncoop']}"
                     if not isinstance(v["time_coop"], NotMeasured) else str(v["time_coop"])))
    if "re_observe" in v:
        after = next(k for k, row in enumerate(rows) if row[0] == labels["aborted"])
        rows.insert(after + 1, (labels["re_observe"], str(v["re_observe"])))
    note = "Times are means over executed trials, grouped by the executed plan's cooperation."
    if r.not_measured:
        note += (f" Execution was not measured ({r.not_measured}: the trials stopped after the motion screening), "
                 "so every execution metric is shown as not measured; Aborted counts only the aborts before "
                 "execution (validity gate, motion screening).")
    if "re_observe" in v:
        note += (" A re-observe decision releases no plan: it is neither a success nor a failure nor an abort "
                 "(and, like a failed plan, agrees with no task or target).")
    return Table("table5", f"Field evaluation results (N = {r.n}; paper Table 5)", ("Metric", "Value"),
                 tuple(rows), note)


def _table7(r: Report) -> Table:
    rows = tuple((name, f"{rate_of(r, k).numerator}/{rate_of(r, k).denominator}", rate_of(r, k).as_percent())
                 for name, k in (("Precondition satisfaction (PSR)", "psr"), ("Feasibility/executability (FnE)", "fne"),
                                 ("Correct action sequence (CAS)", "cas"), ("Hallucination flag (HR)", "hr"),
                                 ("PSR ∧ FnE ∧ CAS", "v_plan"), ("PSR ∧ FnE ∧ CAS ∧ ¬HR", "v_strict")))
    return Table("table7", "Validation-stage diagnostic (paper Table 7)", ("Validation criterion", "Passed", "Rate"),
                 rows)


def _table13(r: Report) -> Table:
    rows = []
    for validity in metrics.VALIDITIES:
        rows.append((f"v = {'V_strict' if validity == 'strict' else 'V_plan'} "
                     f"({'Eqs. 36-38 as written' if validity == 'strict' else 'as the paper reports'})",
                     *(value_of(r, f"{stem}_{validity}").as_percent() for stem, _, _ in metrics.VALIDITY_AWARE)))
    return Table("table13", "Validity-aware reinterpretation (paper Table 13)",
                 ("Denominator", "VF-DA (Eq. 36)", "VEC (Eq. 37)", "ARI (Eq. 38)", "P(v ∧ e)"), tuple(rows),
                 "Eqs. (36)-(37) are written over the strict indicator v_i (V_strict); the paper's printed values "
                 "(61.0, 65.9, 29.6, 54.0) come out over V_plan. Both are shown. e_i = successful and safe.")


def _table8(r: Report) -> Table:
    rows = tuple((breakdown.TASK_NAMES.get(s.task, "Overall" if s.task == "overall" else s.task), str(s.n),
                  *(s.rates[k].as_percent() for k, _ in breakdown.STRATIFIED_COLUMNS)) for s in r.strata)
    return Table("table8", "Task-stratified performance by reference task (paper Table 8)",
                 ("Task", "N", *(name for _, name in breakdown.STRATIFIED_COLUMNS)), rows)


def odds_ratio_text(odds: float) -> str:
    """Fisher's sample odds ratio ad/bc in words where it is not a number: never "nan" or "inf"."""
    if math.isnan(odds):
        return "n/a: ad = bc = 0 in the 2x2 table"
    if math.isinf(odds):
        return "unbounded: bc = 0 < ad"
    return f"{odds:.2f}"


def _table9(r: Report) -> tuple[Table, ...]:
    a = r.attribution
    causes = [c for c, _ in CAUSES if c != "unattributed" or any(f.cause == c for f in a.flips)]
    names = dict(CAUSES)
    rows = [("Agreement", str(a.agreement.numerator), *("–" for _ in causes))]
    for kind, label in KINDS:
        rows.append((label, str(sum(1 for f in a.flips if f.kind == kind)), *(str(a.table[kind][c]) for c in causes)))
    rows.append(("All cooperation flips", str(len(a.flips)),
                 *(str(sum(a.table[k][c] for k, _ in KINDS)) for c in causes)))
    f = a.fisher
    note = (f"Flips: {a.flips_hallucinated} of hallucination-flagged vs {a.flips_grounded} of hallucination-free "
            f"trials; two-sided Fisher exact test p = {f.p_value:.3f} (odds ratio {odds_ratio_text(f.odds_ratio)}). "
            f"Perception-attributable flips: {a.perception}. Cooperation agreement bound with correct relational "
            f"FACTs: {a.oracle_bound} (observed {a.agreement}). Flips per task: "
            + ", ".join(f"{breakdown.TASK_NAMES.get(t, t)} {rate}" for t, rate in a.by_task.items()) + ".")
    out = [Table("table9", "Cooperation-flip attribution, deductive (paper Table 9)",
                 ("Cooperation outcome", "n", *(names[c] for c in causes)), tuple(rows), note)]
    if a.observed is not None:
        obs = tuple((label, *(str(a.observed[kind][c]) for c, _ in CAUSES)) for kind, label in KINDS)
        out.append(Table("table9_observed", "Cooperation-flip attribution read off the logged FACT sets",
                         ("Cooperation outcome", *(n for _, n in CAUSES)), obs))
    flips = tuple((fl.trial_id, breakdown.TASK_NAMES.get(fl.task_ref, fl.task_ref), dict(KINDS)[fl.kind],
                   names[fl.cause], names[fl.observed] if fl.observed else "–") for fl in a.flips)
    out.append(Table("flips", "Cooperation flips, trial by trial",
                     ("Trial", "Task", "Flip", "Deductive cause", "Observed cause"), flips))
    return tuple(out)


def _table10(r: Report) -> Table:
    c = r.rule
    base = "the logged rule baseline" if c.baseline_logged else "the reference labels (rule sheet)"
    rows = (("Trials with the same action", str(c.same)),
            ("  execution: ASR", str(c.same_asr)), ("  execution: successful-and-safe", str(c.same_ss)),
            ("  cooperation agreement (CDA)", str(c.same_cda)),
            ("Trials with a different action", str(c.different)),
            ("  logically valid alternatives (V_plan)", str(c.different_valid_plan)),
            ("  logically valid alternatives (V_strict)", str(c.different_valid_strict)))
    return Table("table10", "Comparison with the rule-based baseline (paper Table 10)", ("Evaluation", "Result"),
                 rows, f"Same action = same task on the same target as {base}.")


def _count(cell: breakdown.Cell) -> str:
    return str(cell.numerator) if isinstance(cell, Rate) else "–"


def _table11(r: Report) -> Table:
    shown = [(k, label) for k, label in breakdown.OUTCOMES if k not in breakdown.OPTIONAL_OUTCOMES
             or (isinstance(c := r.outcomes[k], Rate) and c.numerator)
             or (k == "re_observe" and "re_observe" in r.values)]
    rows = tuple((label, _count(r.outcomes[k]), r.outcomes[k].as_percent()) for k, label in shown)
    return Table("table11", f"Execution outcome breakdown (N = {r.n}; paper Table 11)",
                 ("Outcome category", "Count", "Share"), rows)


def _versus(r: Report) -> Table:
    m = matched(r.comparison)
    rows = tuple((row.published.label, row.published.source, row.published.printed, row.ours,
                  "–" if row.match is None else "yes" if row.match else "no") for row in r.comparison)
    unmeasured = sum(1 for row in r.comparison if row.match is None)
    return Table("versus", "This run beside the paper's published numbers",
                 ("Quantity", "Paper source", "Paper", "This run", "Match"), rows,
                 f"Reproduced {m.numerator} of {m.denominator} published numbers (counts where the paper prints "
                 "them, else the value at the printed precision)"
                 + (f"; {unmeasured} not measured by this run." if unmeasured else "."))


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{x:.2f}"


def sgg_table(s: SggRecall) -> Table:
    """The admitted relations' per-predicate recall (R@K), with the overall R@K and mR@K."""
    head = ("Predicate", "GT triplets", "Scenes", *(f"R@{k}" for k in s.ks))
    rows = [(p.predicate, str(p.gt_triplets), str(p.scenes), *(_pct(p.recall[k]) for k in s.ks))
            for p in s.predicates]
    if s.scored:
        rows.append(("All predicates (R@K)", str(sum(p.gt_triplets for p in s.predicates)), str(s.scenes),
                     *(_pct(s.recall[k]) for k in s.ks)))
        rows.append(("Mean over predicates (mR@K)", "–", str(s.scenes), *(_pct(s.mean_recall[k]) for k in s.ks)))
    return Table("sgg_recall", f"Scene-graph relation recall of the admitted FACTs ({s.perception})", head,
                 tuple(rows), s.note)


def build_tables(r: Report) -> tuple[Table, ...]:
    """Every table of the report, in reading order."""
    sgg = (sgg_table(r.sgg),) if r.sgg is not None else ()
    return (_table5(r), _table7(r), _table13(r), _table8(r), *_table9(r), _table11(r), _table10(r), *sgg, _versus(r))
