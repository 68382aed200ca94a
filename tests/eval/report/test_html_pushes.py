"""The per-trial viewer's push part (agrilogic/eval/report/html_pushes.py)."""

from __future__ import annotations

from agrilogic.eval.report.html_pushes import pushes_html

PUSH = {"index": 0, "object_id": 43, "direction": "away_blade", "orientation": "camera",
        "contact_occluder": False, "occluder_displacement_m": 0.0, "visible_fraction_before": 0.84,
        "visible_fraction_after": 0.84, "access_rays_blocked_before": 3, "access_rays_blocked_after": 3,
        "access_rays_total": 9, "clear_after": False}


def test_old_records_show_nothing() -> None:
    assert pushes_html({"executed": True, "success": True}) == ""


def test_pushes_and_revisions_are_shown() -> None:
    html = pushes_html({"pushes": [PUSH, {**PUSH, "index": 1, "direction": "up", "contact_occluder": True,
                                          "access_rays_blocked_after": 0, "clear_after": True}],
                        "loop": {"protocol": "closed", "observations": 2, "end": "clear", "extra_time_s": 2.5,
                                 "revisions": [{"after_push": 0, "verdict": "accepted", "violations": []}]}})
    assert "away_blade (camera)" in html and "<td>no</td>" in html and "<td>yes</td>" in html
    assert "3 → 3 of 9" in html and "blocked" in html and "clear" in html
    assert "protocol closed, 2 look(s), end clear, extra time 2.50 s" in html
    assert "after push 0: accepted" in html


def test_a_rejected_revision_says_why() -> None:
    html = pushes_html({"pushes": [PUSH], "loop": {"protocol": "closed", "revisions": [
        {"after_push": 0, "verdict": "rejected", "violations": ["repeated_push"], "reason": "pushed <again>"}]}})
    assert "rejected (repeated_push): pushed &lt;again&gt;" in html


def test_the_no_push_counterfactual_is_shown() -> None:
    html = pushes_html({"pushes": [PUSH], "no_push": {"outcome": "success_safe", "success": True,
                                                      "access": {"rays": 9, "leaf_blocked": 0}}})
    assert "Approach alone</b> (no push, in a copy of the scene): success_safe, 0 of 9 access rays" in html
    aborted = pushes_html({"pushes": [PUSH], "no_push": {"outcome": "abort", "reasons": ["infeasible: <x>"]}})
    assert "abort (infeasible: &lt;x&gt;)" in aborted


def test_the_aimed_approach_is_shown_with_what_it_kept_or_why_not() -> None:
    loop = {"protocol": "closed", "aim": "access", "aims": [
        {"at": "max_pushes", "before": "camera", "blocked_before": 9,
         "blocked": [["camera", 9, 0], ["tilt15_below", 0, 2]], "screened": ["tilt15_below"],
         "chosen": "tilt15_below", "side": "left", "reason": None},
        {"at": "after_approach", "before": "tilt15_below", "blocked_before": 4, "blocked": [["camera", 9, 0]],
         "screened": [], "chosen": None, "side": None, "reason": "no <better>"}]}
    html = pushes_html({"pushes": [PUSH], "loop": loop})
    assert "max_pushes: camera with 9 leaf-blocked access ray(s), the best orientation 0; approached with " \
           "tilt15_below (left arm)" in html
    assert "after_approach: tilt15_below with 4 leaf-blocked access ray(s), the best orientation 9; kept as " \
           "it was: no &lt;better&gt;" in html
    alone = pushes_html({"loop": {"protocol": "closed", "aims": loop["aims"][:1]}})  # no push: the aim alone
    assert "Aimed approach" in alone and "<table>" not in alone


def test_malformed_aims_in_a_run_log_show_what_they_can() -> None:
    """A run log is untrusted: aims that are no list, entries that are no object and blocked rays of
    the wrong shape (an older record's [orientation, rays] pairs included) give no error."""
    for aims in ("x", [1, None], [{"at": "after_approach", "blocked": [["camera"], ["tilt15_below", "9"], 5]}],
                 [{"at": "after_approach", "blocked": "rays", "chosen": "camera", "side": "left"}]):
        html = pushes_html({"loop": {"protocol": "closed", "aims": aims}})  # type: ignore[typeddict-item]
        assert isinstance(html, str)
    shown = pushes_html({"loop": {"protocol": "closed", "aims": [{"at": "after_approach", "blocked": [["c", 2, 0]]}]}})
    assert "the best orientation 2" in shown
