"""The per-trial viewer's robot's looks and second view (agrilogic/eval/report/html_looks.py).

The records are shaped as the campaign writes them: ``seen`` as agrilogic/eval/trial/look.py
(``PerceivedLook``: the view's ``to_json`` with target_seen, target_match_m, flexible_occluders,
clear), ``execution.loop`` as agrilogic/sim/push_loop.py (look robot, looks agreeing), and
``second_view`` as agrilogic/eval/trial/run.py (``SecondView.to_json`` with first and outcome).
"""

from __future__ import annotations

import base64
import json
import shutil
from pathlib import Path
from typing import Any

import pytest

from agrilogic.cli import main
from agrilogic.eval.report.html_looks import looks_html, second_view_html, second_view_on
from agrilogic.eval.report.html_pushes import pushes_html

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "run"
PNG = b"\x89PNG\r\n\x1a\n" + b"look-pixels" * 8
B64 = base64.b64encode(PNG).decode("ascii")
PUSH = {"index": 0, "object_id": 7, "arm": "secondary", "direction": "up", "orientation": "camera",
        "contact_occluder": True, "occluder_displacement_m": 0.12, "visible_fraction_before": 0.4,
        "visible_fraction_after": 0.9, "access_rays_total": 9, "access_rays_blocked_before": 5,
        "access_rays_blocked_after": 0, "clear_after": True, "revision": 0}


def _seen(k: int, image: str | None, clear: bool = True, target_seen: bool = True,
          occluders: list[int] | None = None) -> dict[str, Any]:
    return {"perception": "sgg", "source": "model", "offset_m": [0.0, 0.0, 0.0], "image": image, "objects": 6,
            "render_s": 0.0, "perceive_s": 0.8123, "target_seen": target_seen,
            "target_match_m": 0.0123 if target_seen else None, "flexible_occluders": occluders or [],
            "clear": clear, "k": k}


def _execution(first_image: str | None, second_image: str | None) -> dict[str, Any]:
    """Two pushes: the first look disagrees with the simulator (a leaf seen, rays clear), the second agrees."""
    return {"executed": True, "success": True, "abort_reason": None, "exec_time_s": 12.0, "safety_events": [],
            "pushes": [{**PUSH, "seen": _seen(1, first_image, clear=False, occluders=[7])},
                       {**PUSH, "index": 1, "revision": 1, "seen": _seen(2, second_image)}],
            "loop": {"protocol": "closed", "max_pushes": 3, "observations": 2, "end": "clear", "extra_time_s": 5.1,
                     "revisions": [{"after_push": 0, "verdict": "accepted", "violations": []}],
                     "look": "robot", "looks_agreeing_with_simulator": 1}}


SECOND = {"perception": "sgg", "source": "model", "offset_m": [0.12, 0.0, 0.0], "image": "trials/t1/rgb-second.png",
          "objects": 7, "render_s": 0.2, "perceive_s": 0.7, "seconds": 1.05, "objects_fused": 8,
          "relations_fused": 11,
          "fusion": {"matched": [{"second": 4, "first": 3, "distance_m": 0.011}], "added": [{"second": 5, "fused": 12}],
                     "dropped": [9]},
          "first": {"mode": "reobserve", "planning": "standard", "outcome": "re-observe",
                    "uncertain_facts": ["rel(3,occluded,7)"],
                    "candidate_plan": {"task": "harvest", "target_id": 3, "cooperation": False, "actions": []}},
          "outcome": "plan"}


@pytest.fixture()
def run(tmp_path: Path) -> Path:
    root = tmp_path / "run"
    (root / "trials" / "t1").mkdir(parents=True)
    (root / "campaign.json").write_text("{}")
    (root / "trials" / "t1" / "look-plan-1.png").write_bytes(PNG)
    return root


def test_each_look_is_shown_beside_the_simulators_measurement(run: Path) -> None:
    html = pushes_html(_execution("trials/t1/look-plan-1.png", None), run)
    assert "The robot's looks</b> (perception sgg, model): the robot's look decided whether the view was " \
           "clear; the simulator's access rays agreed on 1 of 2 look(s)." in html
    first, second = html.split("<tr><td>")[-2:]  # the looks table's two rows (after the pushes table's)
    assert "clear: 0 of 9 access rays leaf-blocked, visible fraction 0.90" in first
    assert "<td>not clear</td><td>seen (matched within 0.0123 m)</td><td>7</td><td>6</td>" in first
    assert '<td class="no">disagree</td><td>0.81</td>' in first
    assert "<td>clear</td>" in second and "<td>none</td>" in second and '<td class="yes">agree</td>' in second
    assert html.count(f"data:image/png;base64,{B64}") == 1  # the first look's image; the second has none
    assert "The robot's look after action 0 (trials/t1/look-plan-1.png)." in html


def test_a_look_that_missed_the_target_says_so(run: Path) -> None:
    ex = _execution(None, None)
    ex["pushes"][0]["seen"] = _seen(1, None, clear=False, target_seen=False)
    assert "<td>not clear</td><td>not seen</td>" in looks_html(ex, run)


def test_a_look_image_outside_the_run_is_not_embedded(run: Path) -> None:
    secret = run.parent / "secret.png"
    secret.write_bytes(PNG)  # a real image, but not the run's
    for name in ("../secret.png", str(secret)):
        html = looks_html(_execution(name, "trials/t1/missing.png"), run)
        assert html.count("look image not embedded: outside the run directory") == 1
        assert "look image not embedded: cannot be read" in html
        assert B64 not in html and "base64" not in html


def test_a_planner_views_log_reaches_the_look_images_of_the_run(run: Path) -> None:
    view = run / "planners" / "rules"
    view.mkdir(parents=True)  # the look's path is relative to the run, not rewritten for the view
    assert B64 in looks_html(_execution("trials/t1/look-plan-1.png", None), view)


def test_old_records_show_nothing_new(run: Path) -> None:
    old = {"executed": True, "success": True, "abort_reason": None, "exec_time_s": 9.5, "safety_events": [],
           "pushes": [PUSH], "loop": {"protocol": "closed", "observations": 1, "end": "clear", "revisions": []}}
    assert looks_html(old, run) == ""
    html = pushes_html(old, run)
    assert html == pushes_html(old) and "robot" not in html and "<img" not in html
    assert second_view_html({"trial_id": "t1"}, run) == ""
    assert not second_view_on(run)


def test_the_second_view_shows_what_changed(run: Path) -> None:
    (run / "trials" / "t1" / "rgb-second.png").write_bytes(PNG)
    raw = {"trial_id": "t1", "second_view": SECOND, "confidence": {"mode": "reobserve", "outcome": "plan"},
           "plan": {"task": "harvest", "target_id": 3, "cooperation": True, "actions": []},
           "scene": {"predicted": {"objects": [], "relations": [  # the fused scene, in the first view's ids
               {"subject": 3, "predicate": "occluded", "object": 7, "score": 0.9132}]}}}
    html = second_view_html(raw, run)
    assert "Second view</b>: taken, the camera moved (+0.120, +0.000, +0.000) m" in html
    assert "model saw 7 object(s)" in html
    assert "the fused scene has 8 objects and 11 relations. Fusion: 1 object(s) matched to the first view's, " \
           "1 added (5 → new id 12), 1 left out (outside the first image, or of a class not added) (9).</p>" in html
    assert "<summary>Matched objects (second view → first view)</summary><p>4 → 3 (0.011 m)</p>" in html
    assert "First view: re-observe, the candidate harvest target 3, cooperation False rested on uncertain " \
           "FACTs rel(3,occluded,7). After fusion: released (it rests on no uncertain FACT); harvest target 3, " \
           "cooperation True (a changed decision); scores in the fused scene: rel(3,occluded,7) 0.913." in html
    assert "render 0.20 s, perception 0.70 s, 1.05 s in all" in html and B64 in html


def test_a_second_view_taken_always_says_it_came_before_the_decision(run: Path) -> None:
    raw = {"trial_id": "t1", "second_view": {**SECOND, "first": None, "outcome": None},
           "plan": {"task": "thin", "target_id": 12, "cooperation": True, "actions": []}}
    html = second_view_html(raw, run)
    assert "Taken before deciding (--second-view always); on the fused scene: thin target 12, cooperation True." \
        in html
    assert "First view:" not in html


def test_a_second_view_that_still_withholds_keeps_the_decision(run: Path) -> None:
    cand = SECOND["first"]["candidate_plan"]
    raw = {"trial_id": "t1", "plan": None, "second_view": {**SECOND, "outcome": "re-observe", "image": "/etc/passwd"},
           "confidence": {"mode": "reobserve", "outcome": "re-observe", "candidate_plan": cand}}
    html = second_view_html(raw, run)
    assert "After fusion: still withheld (re-observe); harvest target 3, cooperation False (the same decision); " \
           "scores in the fused scene: rel(3,occluded,7) –." in html
    assert "second view image not embedded: outside the run directory" in html


def test_the_report_shows_looks_and_second_view_and_where_none_was_taken(tmp_path: Path) -> None:
    run = tmp_path / "run"
    shutil.copytree(FIXTURE, run)
    (run / "campaign.json").write_text(json.dumps({"seed": 0, "trial": {"second_view": True}}))
    (run / "trials" / "t1").mkdir(parents=True)
    (run / "trials" / "t1" / "look-plan-1.png").write_bytes(PNG)
    raw = [json.loads(line) for line in (run / "trials.jsonl").read_text().splitlines()]
    raw[0]["execution"] = _execution("trials/t1/look-plan-1.png", "../outside.png")
    raw[0]["second_view"] = {**SECOND, "image": None}
    (run / "trials.jsonl").write_text("".join(json.dumps(r) + "\n" for r in raw))
    assert main(["report", str(run), "--no-plots"]) == 0
    html = (run / "report" / "report.html").read_text()
    t1, rest = html.split('id="trial-t1"')[1].split('id="trial-t2"')
    assert "The robot's looks" in t1 and B64 in t1 and "look image not embedded: outside the run directory" in t1
    assert "Second view</b>: taken" in t1
    assert rest.count("Second view</b>: not taken (this planner's first decision was not withheld)") == len(raw) - 1
    assert "The robot's looks" not in rest
