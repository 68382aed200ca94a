"""What ``agrilogic report`` prints: the headline line, the task strata (Table 8), the
cooperation-flip attribution (Table 9, Section 4.7) and both readings of the paper's
ambiguous definitions, in the order a researcher reads them."""

from __future__ import annotations

from agrilogic.eval.metrics.attribution import CAUSES, KINDS
from agrilogic.eval.metrics.breakdown import STRATIFIED_COLUMNS, TASK_NAMES
from agrilogic.eval.report.readings import summary_lines
from agrilogic.eval.report.tables import Report

#: The headline line: (label, metric key).
SUMMARY = (("PSR", "psr"), ("FnE", "fne"), ("CAS", "cas"), ("V_plan", "v_plan"), ("V_strict", "v_strict"),
           ("DA", "da"), ("CDA", "cda"), ("HR", "hr"), ("ASR", "asr"), ("successful+safe", "ss"),
           ("UEPR", "uepr"))


def headline(report: Report, indent: str = "  ") -> list[str]:
    """The metrics line, the VF-DA/VEC line and, for a campaign, the admitted relations' recall."""
    v = report.values
    lines = [indent + ", ".join(f"{name} {v[key]}" for name, key in SUMMARY)
             + (f", re-observe {v['re_observe']}" if "re_observe" in v else ""),
             f"{indent}VF-DA {v['vf_da_strict']} over V_strict, {v['vf_da_plan']} over V_plan; "
             f"VEC {v['vec_strict']} / {v['vec_plan']}"]
    if report.sgg is not None and report.sgg.scored:
        k = report.sgg.ks[0]
        lines.append(f"{indent}admitted relations vs ground truth: R@{k} {report.sgg.recall[k]:.2f}, "
                     f"mR@{k} {report.sgg.mean_recall[k]:.2f} over {report.sgg.scenes} scenes")
    return lines


def strata(report: Report, indent: str = "  ") -> list[str]:
    """Table 8 as aligned text: one row per reference task, then overall."""
    head = ["Task", "N", *(label for _, label in STRATIFIED_COLUMNS)]
    rows = [[TASK_NAMES.get(r.task, r.task.capitalize()), str(r.n), *(str(r.rates[k]) for k, _ in STRATIFIED_COLUMNS)]
            for r in report.strata]
    widths = [max(len(row[i]) for row in [head, *rows]) for i in range(len(head))]
    fmt = [f"{indent}  " + "  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in
                                     enumerate(zip(row, widths, strict=True))).rstrip() for row in [head, *rows]]
    return [f"{indent}task strata (Table 8):", *fmt]


def _lower(name: str) -> str:
    return name[:1].lower() + name[1:]


def attribution(report: Report, indent: str = "  ") -> list[str]:
    """Table 9 and Section 4.7 in three lines."""
    a = report.attribution
    parts = []
    for kind, label in KINDS:
        causes = ", ".join(f"{a.table[kind][c]} {_lower(name)}" for c, name in CAUSES if a.table[kind][c])
        parts.append(f"{sum(a.table[kind].values())} {label.split(' (')[1].rstrip(')')}"
                     + (f" ({causes})" if causes else ""))
    fisher, hall, grounded = a.fisher, a.flips_hallucinated, a.flips_grounded
    by_task = ", ".join(f"{TASK_NAMES.get(t, t).lower()} {r.numerator}/{r.denominator}" for t, r in a.by_task.items())
    lines = [f"{indent}attribution (Table 9): {len(a.flips)} cooperation flips = " + " + ".join(parts)
             + f"; perception-attributable {a.perception}",
             f"{indent}  flips in hallucinated plans {hall.numerator}/{hall.denominator}"
             f" vs grounded {grounded.numerator}/{grounded.denominator}, Fisher's exact p = "
             f"{fisher.p_value:.2f}; cooperation agreement with correct FACTs (bound) {a.oracle_bound}",
             f"{indent}  flips by task: {by_task or '–'}"]
    if a.observed is not None:
        seen = ", ".join(f"{n} {_lower(name)}" for c, name in CAUSES
                         if (n := sum(a.observed[k][c] for k, _ in KINDS)))
        lines.append(f"{indent}  observed from the logged FACT sets: {seen or 'no flips'}")
    return lines


def summary(report: Report, indent: str = "  ") -> list[str]:
    """Every line ``agrilogic report`` prints about one report."""
    return [*headline(report, indent), *strata(report, indent), *attribution(report, indent),
            *summary_lines(report.values, indent)]
