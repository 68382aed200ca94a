"""Every Section 4 metric as a count over per-trial indicators, with its numerator and denominator.

Each function takes the trials and returns a :class:`~agrilogic.eval.metrics.rate.Rate` (or a
:class:`~agrilogic.eval.metrics.rate.Mean` for times), which renders like the paper:
``0.82 (41/50)``. Equation numbers are the
paper's.

The validity-aware metrics (Eqs. 36-38 and P(v and e)) take ``validity``:
``"strict"`` uses v_i of Eq. (35) (PSR, FnE, CAS and no hallucination), as the
equations are written; ``"plan"`` uses v_i^plan (PSR, FnE, CAS), the denominator the
paper's reported values (61.0, 65.9, 29.6, 54.0) actually come out over (41 trials).
The report prints both, labelled; see docs/evaluation.md.

They also take ``execution``, the reading of e_i: ``"safe"`` (successful and safe, as
Section 4.2 defines VEC; the default and the unsuffixed keys) or ``"success"`` (the
"execution-success indicator" of Eq. (37)'s text; keys ``vec_success_plan`` ...).
:func:`uepr_paper` is the paper's reading of Eq. (33) (invalid plans = the aborts for an
invalid logical plan, 12/12), printed beside ours.

:func:`compute_all` puts a :class:`~agrilogic.eval.metrics.measured.NotMeasured` in place of every
execution metric when the trials were only screened (``--no-execute``), and adds the
re-observe count when confidence-aware planning was on (``--confidence``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

from agrilogic.eval.metrics.measured import EXECUTION_KEYS, execution_reason, not_measured
from agrilogic.eval.metrics.rate import Mean, Rate, Trials, Value, count
from agrilogic.eval.records.record import TrialRecord

Validity = Literal["strict", "plan"]
VALIDITIES: tuple[Validity, ...] = ("strict", "plan")
#: The reading of e_i: successful and safe (Section 4.2), or successful (Eq. 37's text).
Execution = Literal["safe", "success"]
EXECUTIONS: tuple[Execution, ...] = ("safe", "success")


def _v(validity: Validity) -> Callable[[TrialRecord], bool]:
    if validity == "strict":
        return lambda t: t.valid_strict
    if validity == "plan":
        return lambda t: t.valid_plan
    raise ValueError(f"validity must be 'strict' or 'plan', got {validity!r}")


def _e(execution: Execution) -> Callable[[TrialRecord], bool]:
    if execution == "safe":
        return lambda t: t.successful_and_safe
    if execution == "success":
        return lambda t: t.success
    raise ValueError(f"execution must be 'safe' or 'success', got {execution!r}")


# -- logical validity (Tables 5 and 7) ---------------------------------------------
def psr(trials: Trials) -> Rate:
    """Precondition satisfaction rate."""
    return count(trials, lambda t: t.psr)


def fne(trials: Trials) -> Rate:
    """Feasibility and executability."""
    return count(trials, lambda t: t.fne)


def cas(trials: Trials) -> Rate:
    """Correct action sequence."""
    return count(trials, lambda t: t.cas)


def v_plan(trials: Trials) -> Rate:
    """V_plan = mean of v_i^plan = PSR and FnE and CAS (Eq. 35)."""
    return count(trials, lambda t: t.valid_plan)


def v_strict(trials: Trials) -> Rate:
    """V_strict = mean of v_i = V_plan and not HR (Eq. 35)."""
    return count(trials, lambda t: t.valid_strict)


# -- decision agreement (Tables 5 and 8) -------------------------------------------
def da(trials: Trials) -> Rate:
    """Full-tuple decision agreement (Eq. 34)."""
    return count(trials, lambda t: t.decision_agrees)


def tpa(trials: Trials) -> Rate:
    """Task prediction agreement (marginal on tau)."""
    return count(trials, lambda t: t.task_agrees)


def cda(trials: Trials) -> Rate:
    """Cooperation decision agreement (marginal on c)."""
    return count(trials, lambda t: t.coop_agrees)


def tsa(trials: Trials) -> Rate:
    """Target selection agreement (marginal on eta)."""
    return count(trials, lambda t: t.target_agrees)


def hr(trials: Trials) -> Rate:
    """Trial-level hallucination rate (Section 4.2)."""
    return count(trials, lambda t: t.hallucination)


# -- execution (Tables 5, 8 and 11) ------------------------------------------------
def asr(trials: Trials) -> Rate:
    """Action success rate: completed without abort and with the intended effect."""
    return count(trials, lambda t: t.success)


def successful_and_safe(trials: Trials) -> Rate:
    """Successful-and-safe execution rate: success with no safety risk observed."""
    return count(trials, lambda t: t.successful_and_safe)


def aborted(trials: Trials) -> Rate:
    """Conservative aborts (any abort reason), reported beside ASR (Section 4.2)."""
    return count(trials, lambda t: t.abort_reason is not None)


def re_observe(trials: Trials) -> Rate:
    """Re-observe decisions (``--confidence``): neither a success nor a failure nor an abort."""
    return count(trials, lambda t: t.reobserve is True)


def confidence_on(trials: Trials) -> bool:
    """Whether any trial ran with confidence-aware planning (its re-observe flag was logged)."""
    return any(t.reobserve is not None for t in trials)


def uepr(trials: Trials) -> Rate:
    """Unsafe execution prevention rate (Eq. 33): invalid plans aborted before execution / invalid plans."""
    return count(trials, lambda t: not t.executed, within=lambda t: t.logically_invalid)


def uepr_paper(trials: Trials) -> Rate:
    """UEPR as the paper counts it (Section 4.8, 12/12): the aborts for an invalid logical plan
    that were aborted before execution, over those aborts. Ours (:func:`uepr`) also counts an
    invalid plan that slipped through and was executed."""
    return count(trials, lambda t: not t.executed, within=lambda t: t.abort_reason == "invalid_plan")


def exec_time(trials: Trials, cooperative: bool) -> Mean:
    """Mean execution time [s] of executed trials whose plan was (not) cooperative (Table 5).

    Grouped by the executed plan's cooperation decision, since the time measures the
    motion that ran; trials without a logged time are left out.
    """
    times = [t.exec_time_s for t in trials
             if t.executed and t.exec_time_s is not None and t.planned_cooperation == cooperative]
    return Mean(float(sum(times)), len(times))


# -- validity-aware reinterpretation (Table 13) ------------------------------------
def vf_da(trials: Trials, validity: Validity = "strict") -> Rate:
    """Validity-filtered DA, sum(v_i a_i) / sum(v_i) (Eq. 36)."""
    return count(trials, lambda t: t.decision_agrees, within=_v(validity))


def vec(trials: Trials, validity: Validity = "strict", execution: Execution = "safe") -> Rate:
    """Validity-to-execution consistency, sum(v_i e_i) / sum(v_i) (Eq. 37)."""
    return count(trials, _e(execution), within=_v(validity))


def ari(trials: Trials, validity: Validity = "strict", execution: Execution = "safe") -> Rate:
    """Autonomy-realization indicator, sum(v_i e_i (1 - a_i)) / sum(v_i e_i) (Eq. 38)."""
    v, e = _v(validity), _e(execution)
    return count(trials, lambda t: not t.decision_agrees, within=lambda t: v(t) and e(t))


def p_valid_and_executed(trials: Trials, validity: Validity = "strict", execution: Execution = "safe") -> Rate:
    """P(v and e): valid plans that executed successfully (and safely, by default), over all trials (Table 13)."""
    v, e = _v(validity), _e(execution)
    return count(trials, lambda t: v(t) and e(t))


#: (key, label, function) for every single-number metric, in the order of Tables 5 and 13.
SIMPLE: tuple[tuple[str, str, Callable[[Trials], Rate]], ...] = (
    ("psr", "PSR (precondition satisfaction rate)", psr),
    ("fne", "FnE (feasibility and executability)", fne),
    ("cas", "CAS (correct action sequence)", cas),
    ("v_plan", "V_plan (PSR ∧ FnE ∧ CAS, Eq. 35)", v_plan),
    ("v_strict", "V_strict (V_plan ∧ ¬HR, Eq. 35)", v_strict),
    ("da", "DA (full-tuple agreement, Eq. 34)", da),
    ("tpa", "TPA (task prediction agreement)", tpa),
    ("cda", "CDA (cooperation decision agreement)", cda),
    ("tsa", "TSA (target selection agreement)", tsa),
    ("hr", "HR (hallucination rate)", hr),
    ("asr", "ASR (action success rate)", asr),
    ("ss", "Successful-and-safe execution rate", successful_and_safe),
    ("aborted", "Aborted (conservative aborts)", aborted),
    ("uepr", "UEPR (invalid plans blocked before execution, Eq. 33)", uepr),
    ("uepr_paper", "UEPR, the paper's reading (aborts for an invalid logical plan, Section 4.8)", uepr_paper),
)
#: (key stem, label, function) for the validity-aware metrics; keys get ``_strict`` / ``_plan``.
VALIDITY_AWARE: tuple[tuple[str, str, Callable[[Trials, Validity], Rate]], ...] = (
    ("vf_da", "VF-DA (Eq. 36)", vf_da),
    ("vec", "VEC (Eq. 37)", vec),
    ("ari", "ARI (Eq. 38)", ari),
    ("p_ve", "P(v ∧ e)", p_valid_and_executed),
)
#: The metrics built on e_i; keys ``{stem}_success_{validity}`` hold the "successful" reading.
E_READING: dict[str, Callable[[Trials, Validity, Execution], Rate]] = {
    "vec": vec, "ari": ari, "p_ve": p_valid_and_executed}
E_READING_STEMS: tuple[str, ...] = tuple(E_READING)
SUCCESS_KEYS: tuple[str, ...] = tuple(f"{stem}_success_{v}" for stem in E_READING_STEMS for v in VALIDITIES)
EXECUTION_LABEL: dict[Execution, str] = {"safe": "e = successful and safe (Section 4.2)",
                                         "success": "e = successful (Eq. 37's text)"}
VALIDITY_LABEL: dict[Validity, str] = {"strict": "over V_strict (as Eqs. 36-38 are written)",
                                       "plan": "over V_plan (as the paper's values come out)"}



def compute_all(trials: Trials) -> dict[str, Value]:
    """Every single-number metric by key (``psr`` ... ``uepr``, ``vf_da_strict`` ... ``p_ve_plan``,
    ``time_coop``, ``time_noncoop``; ``re_observe`` when confidence-aware planning was on).

    The keys of :data:`~agrilogic.eval.metrics.measured.EXECUTION_KEYS` are
    :class:`~agrilogic.eval.metrics.measured.NotMeasured` when a trial's execution was skipped.
    """
    out: dict[str, Value] = {key: fn(trials) for key, _, fn in SIMPLE}
    for stem, _, fn2 in VALIDITY_AWARE:
        for validity in VALIDITIES:
            out[f"{stem}_{validity}"] = fn2(trials, validity)
    for stem, fn3 in E_READING.items():
        for validity in VALIDITIES:
            out[f"{stem}_success_{validity}"] = fn3(trials, validity, "success")
    out["time_coop"] = exec_time(trials, cooperative=True)
    out["time_noncoop"] = exec_time(trials, cooperative=False)
    if confidence_on(trials):
        out["re_observe"] = re_observe(trials)
    reason = execution_reason(trials)
    if reason is not None:
        for key in (*EXECUTION_KEYS, *SUCCESS_KEYS, "uepr_paper"):
            out[key] = not_measured(key, reason)
    return out


def labels() -> dict[str, str]:
    """A human label for every key of :func:`compute_all`."""
    out = {key: label for key, label, _ in SIMPLE}
    for stem, label, _ in VALIDITY_AWARE:
        for validity in VALIDITIES:
            out[f"{stem}_{validity}"] = f"{label} {VALIDITY_LABEL[validity]}"
            if stem in E_READING_STEMS:
                out[f"{stem}_{validity}"] += f", {EXECUTION_LABEL['safe']}"
                out[f"{stem}_success_{validity}"] = (f"{label} {VALIDITY_LABEL[validity]}, "
                                                     f"{EXECUTION_LABEL['success']}")
    out["time_coop"] = "Execution time, cooperative plans"
    out["time_noncoop"] = "Execution time, non-cooperative plans"
    out["re_observe"] = "Re-observe (decision rests on an uncertain FACT, --confidence)"
    return out
