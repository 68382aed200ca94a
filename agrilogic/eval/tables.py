"""The report's tables as plain values (built once, rendered as Markdown and as HTML).

Every rate cell carries its counts ("0.82 (41/50)"); :func:`build_tables` lays the
paper's Tables 5, 7, 8, 9, 10, 11 and 13 out over a run, and the side-by-side
comparison with the published numbers.
"""

from __future__ import annotations

from dataclasses import dataclass

from agrilogic.eval import breakdown, metrics
from agrilogic.eval.attribution import CAUSES, KINDS, Attribution, attribute
from agrilogic.eval.metrics import Mean, Rate, Trials
from agrilogic.eval.versus import ComparisonRow, compare, matched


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
    """Everything the report shows, computed once from the trials."""

    source: str
    n: int
    values: dict[str, Rate | Mean]
    strata: tuple[breakdown.StratumRow, ...]
    attribution: Attribution
    outcomes: dict[str, Rate]
    rule: breakdown.RuleComparison
    comparison: tuple[ComparisonRow, ...]


def build_report(trials: Trials, source: str) -> Report:
    """Compute every metric and table of the report."""
    return Report(source, len(trials), metrics.compute_all(trials), breakdown.by_task(trials),
                  attribute(trials), breakdown.outcomes(trials), breakdown.rule_comparison(trials),
                  compare(trials))


def rate_of(r: Report, key: str) -> Rate:
    """The Rate behind a metric key (the time keys are Means)."""
    value = r.values[key]
    if not isinstance(value, Rate):
        raise KeyError(f"{key} is not a rate")
    return value


def _table5(r: Report) -> Table:
    labels = metrics.labels()
    v = r.values
    rows = [(labels[k], str(v[k])) for k, _, _ in metrics.SIMPLE]
    rows.insert(11, ("Execution time, cooperative / non-cooperative plans",
                     f"{v['time_coop']} / {v['time_noncoop']}"))
    return Table("table5", f"Field evaluation results (N = {r.n}; paper Table 5)", ("Metric", "Value"),
                 tuple(rows), "Times are means over executed trials, grouped by the executed plan's cooperation.")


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
                     *(rate_of(r, f"{stem}_{validity}").as_percent() for stem, _, _ in metrics.VALIDITY_AWARE)))
    return Table("table13", "Validity-aware reinterpretation (paper Table 13)",
                 ("Denominator", "VF-DA (Eq. 36)", "VEC (Eq. 37)", "ARI (Eq. 38)", "P(v ∧ e)"), tuple(rows),
                 "Eqs. (36)-(37) are written over the strict indicator v_i (V_strict); the paper's printed values "
                 "(61.0, 65.9, 29.6, 54.0) come out over V_plan. Both are shown. e_i = successful and safe.")


def _table8(r: Report) -> Table:
    rows = tuple((breakdown.TASK_NAMES.get(s.task, "Overall" if s.task == "overall" else s.task), str(s.n),
                  *(s.rates[k].as_percent() for k, _ in breakdown.STRATIFIED_COLUMNS)) for s in r.strata)
    return Table("table8", "Task-stratified performance by reference task (paper Table 8)",
                 ("Task", "N", *(name for _, name in breakdown.STRATIFIED_COLUMNS)), rows)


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
            f"trials; two-sided Fisher exact test p = {f.p_value:.3f} (odds ratio {f.odds_ratio:.2f}). "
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


def _table11(r: Report) -> Table:
    rows = tuple((label, str(r.outcomes[k].numerator), r.outcomes[k].as_percent()) for k, label in breakdown.OUTCOMES)
    return Table("table11", f"Execution outcome breakdown (N = {r.n}; paper Table 11)",
                 ("Outcome category", "Count", "Share"), rows)


def _versus(r: Report) -> Table:
    m = matched(r.comparison)
    rows = tuple((row.published.label, row.published.source, row.published.printed, row.ours,
                  "yes" if row.match else "no") for row in r.comparison)
    return Table("versus", "This run beside the paper's published numbers",
                 ("Quantity", "Paper source", "Paper", "This run", "Match"), rows,
                 f"Reproduced {m.numerator} of {m.denominator} published numbers (counts where the paper prints "
                 "them, else the value at the printed precision).")


def build_tables(r: Report) -> tuple[Table, ...]:
    """Every table of the report, in reading order."""
    return (_table5(r), _table7(r), _table13(r), _table8(r), *_table9(r), _table11(r), _table10(r), _versus(r))
