"""Cooperation measured from hand-made records: protocols, pushes by direction, the no-push
counterfactual and the two readings of the label (agrilogic/eval/metrics/cooperation.py)."""

from __future__ import annotations

import math
from typing import Any

from agrilogic.eval.metrics.cooperation import (
    Spread,
    counterfactuals,
    label_counts,
    protocol,
    protocol_rows,
    push_rows,
)


def _push(direction: str, before: float, after: float, contact: bool | None = True,
          moved: float | None = 0.05) -> dict[str, Any]:
    out: dict[str, Any] = {"direction": direction, "visible_fraction_before": before,
                           "visible_fraction_after": after, "occluder_displacement_m": moved}
    if contact is not None:
        out["contact_occluder"] = contact
    return out


def _rec(coop: bool, success: bool, loop: str | None = None, pushes: list[dict[str, Any]] | None = None,
         observations: int = 0, extra_s: float = 0.0, no_push: bool | None = None, events: int = 0,
         rule: str | None = "access", occluded: bool | None = None, time_s: float = 10.0) -> dict[str, Any]:
    ex: dict[str, Any] = {"executed": True, "success": success, "exec_time_s": time_s,
                          "safety_events": [{"t_s": 1.0, "kind": "rigid_contact"}] * events}
    if pushes is not None:
        ex["pushes"] = pushes
    if loop is not None:
        ex["loop"] = {"protocol": loop, "observations": observations, "extra_time_s": extra_s}
    if no_push is not None:
        ex["no_push"] = {"success": no_push}
    ref: dict[str, Any] = {"task": "harvest", "cooperation": coop, "target_id": 1}
    if rule is not None:
        ref["cooperation_rule"] = rule
    if occluded is not None:
        ref["cooperation_occlusion"] = occluded
    return {"reference": ref, "execution": ex, "config": {}}


def test_protocol_of_an_old_record_is_single_shot() -> None:
    assert protocol({"execution": {}, "config": {}}) == "single"
    assert protocol(_rec(True, True, loop="closed")) == "closed"


def test_closed_loop_rows_count_pushes_observations_and_extra_time_per_cooperative_trial() -> None:
    raws = [_rec(True, False, pushes=[_push("away", 0.2, 0.2)]),
            _rec(True, True, pushes=[_push("away", 0.3, 0.9)]),
            _rec(False, True, events=1),
            _rec(True, True, loop="closed", pushes=[_push("away", 0.2, 0.2), _push("up", 0.2, 0.8)],
                 observations=2, extra_s=4.0, time_s=14.0),
            _rec(True, True, loop="closed", pushes=[_push("away", 0.3, 0.9)], observations=1, extra_s=0.0,
                 time_s=10.0),
            _rec(False, True, loop="closed")]
    single, closed = protocol_rows(raws)
    assert (single.protocol, single.trials, single.cooperative, single.cooperative_success) == ("single", 3, 2, 1)
    assert single.pushes == 2 and single.with_loop == 0 and math.isnan(single.extra_time_s)
    assert single.safety_risk == 1 and single.success == 2
    assert (closed.cooperative, closed.cooperative_success, closed.pushes, closed.observations) == (2, 2, 3, 3)
    assert closed.extra_time_s == 2.0 and closed.exec_time_s == 12.0 and closed.safety_risk == 0


def test_pushes_by_direction_median_and_quartiles_of_the_visible_fraction_gain() -> None:
    raws = [_rec(True, True, pushes=[_push("away", 0.2, 0.3), _push("away", 0.2, 0.4, contact=False),
                                     _push("away", 0.2, 0.6, moved=0.1), _push("up", 0.5, 0.5, contact=None,
                                                                               moved=None)])]
    rows = {(p.protocol, p.direction): p for p in push_rows(raws)}
    every, away, up = rows[("single", "*")], rows[("single", "away")], rows[("single", "up")]
    assert every.pushes == 4 and every.contact == 2 and every.contact_measured == 3
    assert away.pushes == 3 and away.contact == 2
    assert math.isclose(away.delta_visible.median, 0.2) and math.isclose(away.delta_visible.q1, 0.15)
    assert math.isclose(away.delta_visible.q3, 0.3)
    assert up.contact_measured == 0 and up.displacement_m.n == 0 and up.delta_visible.median == 0.0


def test_a_push_that_never_touches_the_leaf_counts_as_no_contact() -> None:
    (row, _), = [(p, p) for p in push_rows([_rec(True, False, pushes=[_push("away_blade", 0.8, 0.8,
                                                                         contact=False, moved=0.0)])])
                 if p.direction == "*"]
    assert (row.contact, row.contact_measured) == (0, 1) and row.displacement_m.median == 0.0


def test_counterfactual_says_when_the_push_was_needed_and_when_it_made_things_worse() -> None:
    raws = [_rec(True, True, no_push=False), _rec(True, False, no_push=True), _rec(True, True, no_push=True),
            _rec(True, True), _rec(True, False, loop="closed", no_push=False)]
    single, closed = counterfactuals(raws)
    assert (single.recorded, single.alone_success, single.needed, single.worse) == (3, 2, 1, 1)
    assert (closed.protocol, closed.recorded, closed.needed, closed.worse) == ("closed", 1, 1, 0)


def test_label_counts_read_old_and_new_labels() -> None:
    old = [_rec(True, True, rule=None), _rec(False, True, rule=None)]
    new = [_rec(True, True, occluded=True), _rec(False, True, occluded=True), _rec(False, True, occluded=False)]
    by = {lc.rule: lc for lc in label_counts(old + new)}
    assert (by["occlusion"].trials, by["occlusion"].cooperative, by["occlusion"].occlusion_cooperative) == (2, 1, 1)
    assert by["occlusion"].approach_alone_clear == -1  # an old log cannot say
    assert (by["access"].cooperative, by["access"].occlusion_cooperative, by["access"].approach_alone_clear) == \
        (1, 2, 1)


def test_spread_of_nothing_is_not_measured() -> None:
    assert Spread.of([]).text() == "–" and Spread.of([1.0, 2.0, 3.0]).text(1) == "2.0 [1.5, 2.5]"


def test_aims_count_the_trials_looks_and_re_aimed_approaches() -> None:
    from agrilogic.eval.metrics.cooperation import aim_rows

    def aimed(coop: bool, success: bool, kept: list[str | None]) -> dict[str, Any]:
        rec = _rec(coop, success, "closed")
        rec["execution"]["loop"]["aims"] = [{"at": "no_push", "chosen": c} for c in kept]
        return rec

    raws = [aimed(True, True, ["tilt15_below"]), aimed(False, True, [None, "tilt30_left"]),
            aimed(True, False, [None]), _rec(True, True, "closed"), _rec(False, True)]
    (row,) = aim_rows(raws)
    assert (row.protocol, row.trials, row.cooperative, row.looks, row.kept) == ("closed", 3, 2, 4, 2)
    assert (row.success, row.cooperative_success) == (2, 1)
    assert aim_rows([_rec(True, True, "closed")]) == ()  # no aim recorded: no row


def test_aims_that_are_no_objects_count_nowhere() -> None:
    from agrilogic.eval.metrics.cooperation import aim_rows

    rec = _rec(True, True, "closed")
    rec["execution"]["loop"]["aims"] = [{"chosen": "tilt15_below"}, 7, None]
    (row,) = aim_rows([rec])
    assert (row.trials, row.looks, row.kept) == (1, 1, 1)
