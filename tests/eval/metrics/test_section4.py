"""Every metric against values computed by hand on a six-trial table (the paper's aggregates: test_paper.py)."""

from __future__ import annotations

import math

import pytest

from agrilogic.eval.metrics import section4 as m
from agrilogic.eval.metrics.rate import Mean, Rate
from agrilogic.eval.records.record import TrialRecord


def rec(tid: str, **over: object) -> TrialRecord:
    base: dict[str, object] = dict(
        trial_id=tid, task_ref="thin", task_pred="thin", coop_ref=False, coop_pred=False, target_ref="3",
        target_pred="3", psr=True, fne=True, cas=True, hallucination=False, executed=True, success=True,
        safety_risk=False, abort_reason=None, exec_time_s=None)
    base.update(over)
    return TrialRecord(**base)  # type: ignore[arg-type]


NOT_RUN = dict(executed=False, success=False)
#: The hand-computed table (what each trial is, in words):
SIX = (
    rec("1", coop_ref=True, coop_pred=True, exec_time_s=10.0),     # all agree, valid, cooperative, S&S
    rec("2", target_pred="4", exec_time_s=20.0),                    # other target, valid, S&S
    rec("3", hallucination=True, abort_reason="invalid_plan", **NOT_RUN),  # valid flags, hallucinated, blocked
    rec("4", task_pred="harvest", psr=False, fne=False, cas=False, abort_reason="invalid_plan", **NOT_RUN),
    rec("5", coop_ref=True, abort_reason="infeasible", **NOT_RUN),  # missed cooperation, infeasible
    rec("6", psr=False, safety_risk=True, exec_time_s=30.0),        # invalid plan executed, risky success
)

EXPECTED = {
    "psr": (4, 6), "fne": (5, 6), "cas": (5, 6), "v_plan": (4, 6), "v_strict": (3, 6),
    "da": (3, 6), "tpa": (5, 6), "cda": (5, 6), "tsa": (5, 6), "hr": (1, 6),
    "asr": (3, 6), "ss": (2, 6), "aborted": (3, 6),
    "uepr": (2, 3),  # invalid: 3 and 4 (gate) and 6 (PSR fails); 3 and 4 not executed
    "vf_da_strict": (1, 3), "vf_da_plan": (2, 4),  # v: {1,2,5} / {1,2,3,5}; agree: 1 (and 3)
    "vec_strict": (2, 3), "vec_plan": (2, 4),
    "ari_strict": (1, 2), "ari_plan": (1, 2),  # v and e: {1, 2}; 2 disagrees
    "p_ve_strict": (2, 6), "p_ve_plan": (2, 6),
    "uepr_paper": (2, 2),  # the paper's reading: the gate's aborts (3 and 4), both blocked; 6 not counted
    # e = successful: trial 6's risky success is outside V_plan, so the same as successful and safe here
    "vec_success_strict": (2, 3), "vec_success_plan": (2, 4), "ari_success_strict": (1, 2),
    "ari_success_plan": (1, 2), "p_ve_success_strict": (2, 6), "p_ve_success_plan": (2, 6),
}
#: SIX plus a valid plan, all agreeing, that succeeded with a safety risk: the two readings of e_i part.
SEVEN = (*SIX, rec("7", safety_risk=True))


@pytest.mark.parametrize("key", sorted(EXPECTED))
def test_metric_by_hand(key: str) -> None:
    value = m.compute_all(SIX)[key]
    assert isinstance(value, Rate)
    assert (value.numerator, value.denominator) == EXPECTED[key]


@pytest.mark.parametrize(("key", "safe", "success"), [
    ("vec", {"strict": (2, 4), "plan": (2, 5)}, {"strict": (3, 4), "plan": (3, 5)}),
    ("ari", {"strict": (1, 2), "plan": (1, 2)}, {"strict": (1, 3), "plan": (1, 3)}),  # 7 agrees
    ("p_ve", {"strict": (2, 7), "plan": (2, 7)}, {"strict": (3, 7), "plan": (3, 7)}),
])
def test_both_readings_of_e_by_hand(key: str, safe: dict[str, tuple[int, int]],
                                    success: dict[str, tuple[int, int]]) -> None:
    values = m.compute_all(SEVEN)
    for validity in ("strict", "plan"):
        a, b = values[f"{key}_{validity}"], values[f"{key}_success_{validity}"]
        assert isinstance(a, Rate) and isinstance(b, Rate)
        assert (a.numerator, a.denominator) == safe[validity]
        assert (b.numerator, b.denominator) == success[validity]
    assert "successful and safe" in m.labels()[f"{key}_plan"]
    assert "e = successful (Eq. 37" in m.labels()[f"{key}_success_plan"]


def test_execution_reading_is_checked() -> None:
    with pytest.raises(ValueError, match="'safe' or 'success'"):
        m.vec(SIX, "plan", "lucky")  # type: ignore[arg-type]


def test_every_key_is_checked_and_labelled() -> None:
    keys = set(m.compute_all(SIX))
    assert keys - set(EXPECTED) == {"time_coop", "time_noncoop"}
    assert set(m.labels()) == keys | {"re_observe"}  # re_observe: only with --confidence


def test_execution_times_group_by_the_executed_plans_cooperation() -> None:
    assert m.exec_time(SIX, cooperative=True) == Mean(10.0, 1)
    assert m.exec_time(SIX, cooperative=False) == Mean(50.0, 2)
    assert str(m.exec_time(SIX, cooperative=False)) == "25.0 s (n=2)"
    assert str(Mean(0.0, 0)) == "n/a (n=0)" and math.isnan(Mean(0.0, 0).mean_s)


def test_validity_argument_is_checked() -> None:
    with pytest.raises(ValueError, match="'strict' or 'plan'"):
        m.vf_da(SIX, "loose")  # type: ignore[arg-type]


def test_empty_pools_give_undefined_rates() -> None:
    valid = [t for t in SIX if t.valid_plan and not t.successful_and_safe]
    assert m.ari(valid, "plan") == Rate(0, 0)


def test_re_observe_is_counted_only_with_confidence_on() -> None:
    import dataclasses

    assert "re_observe" not in m.compute_all(SIX)
    on = [dataclasses.replace(t, reobserve=False) for t in SIX[:4]]
    withheld = rec("7", task_pred=None, coop_pred=None, target_pred=None, reobserve=True, **NOT_RUN)
    values = m.compute_all([*on, withheld])
    assert values["re_observe"] == Rate(1, 5) and str(values["re_observe"]) == "0.20 (1/5)"
    assert values["aborted"] == Rate(2, 5)  # a re-observe is not an abort
    assert values["asr"] == Rate(2, 5)  # nor a success
