"""The paper's two ambiguous definitions, both readings side by side, and which one its numbers need.

* e_i in Eqs. (37)-(38) and P(v ∧ e): Section 4.2 defines VEC over "successful and safe
  execution", Eq. (37)'s text calls e_i "the execution-success indicator". Each of VEC, ARI and
  P(v ∧ e) is shown under both readings and both denominators (V_strict, V_plan).
* UEPR (Eq. 33): ours counts every invalid plan (rejected by the gate, or failing PSR or CAS,
  so one that slipped through and executed counts against it); the paper's 12/12 counts the
  aborts for an invalid logical plan. Both are shown.

:func:`paper_verdicts` works out, from the paper's own aggregates alone (Tables 5, 11 and 13),
which reading and denominator can give its printed 65.9 / 29.6 / 54.0, and what each one forces
on the per-trial table (how many logically invalid plans must then have executed successfully,
against Section 4.8's "all invalid logical plans were blocked before execution").
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from itertools import product

from agrilogic.eval.metrics.rate import Value
from agrilogic.eval.metrics.section4 import EXECUTION_LABEL, EXECUTIONS, VALIDITIES, Execution, Validity
from agrilogic.eval.report.tables import Report, Table

#: (stem, label, the paper's printed percent) of the metrics built on e_i (Table 13).
E_METRICS: tuple[tuple[str, str, str], ...] = (("vec", "VEC (Eq. 37)", "65.9"), ("ari", "ARI (Eq. 38)", "29.6"),
                                               ("p_ve", "P(v ∧ e)", "54.0"))
DENOMINATOR: dict[Validity, str] = {"strict": "V_strict", "plan": "V_plan"}
READING_NAME: dict[Execution, str] = {"safe": "successful and safe", "success": "successful"}


def key_of(stem: str, execution: Execution, validity: Validity) -> str:
    """The :func:`~agrilogic.eval.metrics.section4.compute_all` key of one reading."""
    return f"{stem}_{validity}" if execution == "safe" else f"{stem}_success_{validity}"


@dataclass(frozen=True)
class PaperAggregates:
    """The published counts the verdict is worked out from (N = 50)."""

    n: int = 50
    v_plan: int = 41           # Table 5
    v_strict: int = 39         # Table 5
    da_in_v_plan: int = 25     # VF-DA 61.0 = 25/41 (Table 13)
    successful_safe: int = 28  # Table 11, row 1
    successful_risk: int = 2   # Table 11, row 2
    printed: tuple[float, float, float] = (65.9, 29.6, 54.0)  # VEC, ARI, P(v ∧ e), Table 13


@dataclass(frozen=True)
class Verdict:
    """Whether one (reading, denominator) can print the paper's VEC, ARI and P(v ∧ e).

    ``invalid_executed``: the fewest trials outside V_plan that must then have executed
    successfully (None when no table gives the printed numbers); ``coincide_when_risk_fails_fne``:
    the reading gives the same numbers as the other one once both safety-risk trials fail FnE
    (the paper's FnE protocol marks detected contact as an FnE failure).
    """

    execution: Execution
    validity: Validity
    reproduces: bool
    invalid_executed: int | None
    coincide_when_risk_fails_fne: bool


def _pct(k: int, d: int) -> float:
    return round(100.0 * k / d, 1) if d else float("nan")


def _ari_fits(ve: int, agree_cap: int, printed: float) -> bool:
    """Some k of the ``ve`` valid executions disagree with the reference and print ``printed``,
    with the rest (ve - k) within the agreeing trials available."""
    return any(_pct(k, ve) == printed and ve - k <= agree_cap for k in range(ve + 1))


def paper_verdicts(p: PaperAggregates = PaperAggregates()) -> tuple[Verdict, ...]:
    """Enumerate where the 28 successful-and-safe and 2 risky successes can sit among V_strict,
    V_plan ∧ HR and ¬V_plan trials, and keep the placements that print Table 13's numbers."""
    hr_valid, invalid = p.v_plan - p.v_strict, p.n - p.v_plan
    out = []
    for execution, validity in product(EXECUTIONS, VALIDITIES):
        best: int | None = None
        coincide = False
        for ss_s, ss_h, rk_s, rk_h in product(range(p.successful_safe + 1), range(hr_valid + 1),
                                              range(p.successful_risk + 1), range(p.successful_risk + 1)):
            ss_n, rk_n = p.successful_safe - ss_s - ss_h, p.successful_risk - rk_s - rk_h
            if min(ss_n, rk_n) < 0 or ss_s + rk_s > p.v_strict or ss_h + rk_h > hr_valid or ss_n + rk_n > invalid:
                continue
            inside = {"strict": (ss_s, rk_s), "plan": (ss_s + ss_h, rk_s + rk_h)}[validity]
            ve = inside[0] + (inside[1] if execution == "success" else 0)
            den = p.v_strict if validity == "strict" else p.v_plan
            vec, pve = p.printed[0], p.printed[2]
            if _pct(ve, den) != vec or _pct(ve, p.n) != pve or not _ari_fits(ve, p.da_in_v_plan, p.printed[1]):
                continue
            executed_invalid = ss_n + rk_n
            best = executed_invalid if best is None else min(best, executed_invalid)
            coincide = coincide or inside[1] == 0  # no risky success inside: both readings agree
        out.append(Verdict(execution, validity, best is not None, best, coincide))
    return tuple(out)


def verdict_text(verdicts: tuple[Verdict, ...] = ()) -> str:
    """One paragraph: which reading and denominator reproduce 65.9 / 29.6 / 54.0, and at what cost."""
    vs = verdicts or paper_verdicts()
    ok = [v for v in vs if v.reproduces]
    if not ok:
        return "No reading and denominator reproduce the paper's 65.9 / 29.6 / 54.0 from its own aggregates."
    parts = []
    for v in ok:
        parts.append(f"e = {READING_NAME[v.execution]} over {DENOMINATOR[v.validity]} does, with at least "
                     f"{v.invalid_executed} trial(s) outside V_plan executing successfully")
    failing = [f"{READING_NAME[v.execution]} over {DENOMINATOR[v.validity]}" for v in vs if not v.reproduces]
    text = ("From the paper's own aggregates (V_plan 41, V_strict 39, VF-DA 25/41, 28 successful and safe, "
            "2 successful with a safety risk): " + "; ".join(parts) + ". "
            + ("No table gives them with " + ", ".join(failing) + ". " if failing else ""))
    safe = next((v for v in ok if v.execution == "safe"), None)
    if safe is not None and all(v.coincide_when_risk_fails_fne for v in ok):
        text += ("Both readings give the same 27/41, 8/27, 27/50 on any table where the two safety-risk trials fail "
                 "FnE (the FnE protocol counts detected contact as an FnE failure), as examples/trials_paper.csv does; "
                 "the numbers alone do not pick one. Against Section 4.8's 'all invalid logical plans were blocked', "
                 "'successful and safe' is the less contradicted reading (it needs fewer invalid plans to have "
                 "executed). The report's default (unsuffixed keys) is therefore successful and safe over "
                 "V_plan for the paper comparison, V_strict as the equations are written.")
    return text


def reading_rows(values: Mapping[str, Value]) -> tuple[tuple[str, ...], ...]:
    """Rows (metric, e reading, denominator, ours, paper) for the report's readings table."""
    rows: list[tuple[str, ...]] = []
    for stem, label, printed in E_METRICS:
        for execution in EXECUTIONS:
            for validity in VALIDITIES:
                value = values[key_of(stem, execution, validity)]
                ours = value.as_percent() if hasattr(value, "as_percent") else str(value)
                rows.append((label, EXECUTION_LABEL[execution], f"over {DENOMINATOR[validity]}", ours,
                             printed if validity == "plan" else f"{printed} (printed over V_plan)"))
    for key, label, printed in (("uepr", "UEPR, ours: every invalid plan (gate-rejected, or failing PSR or CAS)",
                                 "–"),
                                ("uepr_paper", "UEPR, the paper's reading: aborts for an invalid logical plan",
                                 "1.00 (12/12)")):
        rows.append((label, "–", "–", str(values[key]), printed))
    return tuple(rows)


READINGS_HEADER: tuple[str, ...] = ("Metric", "Reading of e_i", "Denominator", "Ours", "Paper")


def readings_table(report: Report) -> Table:
    """The report's table of both readings, with the verdict worked out from the paper as its note."""
    return Table("readings", "The paper's ambiguous definitions, both readings (Eqs. 33, 37, 38)",
                 READINGS_HEADER, reading_rows(report.values), verdict_text())


def readings_json() -> dict[str, object]:
    """The verdicts for report.json (the values themselves are under ``metrics``)."""
    return {"verdicts": [{"e": READING_NAME[v.execution], "denominator": DENOMINATOR[v.validity],
                          "reproduces_paper": v.reproduces, "min_invalid_plans_executed": v.invalid_executed}
                         for v in paper_verdicts()],
            "text": verdict_text(),
            "keys": {"e = successful and safe": [key_of(s, "safe", v) for s, _, _ in E_METRICS for v in VALIDITIES],
                     "e = successful": [key_of(s, "success", v) for s, _, _ in E_METRICS for v in VALIDITIES],
                     "uepr ours / paper's reading": ["uepr", "uepr_paper"]}}


def summary_lines(values: Mapping[str, Value], indent: str = "  ") -> list[str]:
    """The terminal lines: each e-dependent metric under its four readings, and both UEPRs."""
    lines = [f"{indent}readings (e = successful and safe | e = successful; over V_strict / V_plan):"]
    for stem, label, printed in E_METRICS:
        safe = " / ".join(str(values[key_of(stem, "safe", v)]) for v in VALIDITIES)
        succ = " / ".join(str(values[key_of(stem, "success", v)]) for v in VALIDITIES)
        lines.append(f"{indent}  {label.split(' (')[0]}: {safe} | {succ}  (paper {printed}% over V_plan)")
    lines.append(f"{indent}  UEPR ours {values['uepr']}, paper's reading {values['uepr_paper']} (paper 1.00 (12/12))")
    fits = [f"e = {READING_NAME[v.execution]} over {DENOMINATOR[v.validity]}" for v in paper_verdicts() if v.reproduces]
    lines.append(f"{indent}  the paper's 65.9 / 29.6 / 54.0 come out under: {'; '.join(fits) or 'no reading'} "
                 "(worked out from its aggregates: the readings table of report.md)")
    return lines
