"""The cooperation section of report.md / RESULTS.md from hand-made records
(agrilogic/eval/report/cooperation.py)."""

from __future__ import annotations

from typing import Any

from agrilogic.eval.report.cooperation import cooperation_section, label_table, protocol_table, push_table


def _rec(loop: str | None, coop: bool = True, success: bool = True, pushes: int = 1, rule: str | None = "access",
         no_push: bool | None = None) -> dict[str, Any]:
    ex: dict[str, Any] = {"executed": True, "success": success, "exec_time_s": 12.0, "safety_events": [],
                          "pushes": [{"direction": "away", "contact_occluder": True, "occluder_displacement_m": 0.04,
                                      "visible_fraction_before": 0.2, "visible_fraction_after": 0.7}] * pushes}
    if loop is not None:
        ex["loop"] = {"protocol": loop, "observations": pushes, "extra_time_s": 3.0}
    if no_push is not None:
        ex["no_push"] = {"success": no_push}
    ref: dict[str, Any] = {"task": "harvest", "cooperation": coop, "target_id": 1}
    if rule:
        ref.update(cooperation_rule=rule, cooperation_occlusion=True)
    return {"reference": ref, "execution": ex, "config": {}}


def test_closed_loop_rows_sit_beside_the_single_shot_rows() -> None:
    text = "\n".join(protocol_table([_rec(None), _rec("closed", pushes=2)]))
    single, closed = (line for line in text.splitlines() if line.startswith(("| single", "| closed")))
    assert single.split(" | ")[1:5] == ["1/1", "1.00", "not recorded", "not recorded"]
    assert closed.split(" | ")[1:6] == ["1/1", "2.00", "2.00", "3.0", "12.0"]
    assert "(paper 9.8)" in text


def test_push_table_by_direction_and_protocol() -> None:
    lines = push_table([_rec(None), _rec("closed", pushes=3)])
    assert "| single | away | 1 | 1/1 | 0.040 [0.040, 0.040] | 0.50 [0.50, 0.50] |" in lines
    assert "| closed | * | 3 | 3/3 | 0.040 [0.040, 0.040] | 0.50 [0.50, 0.50] |" in lines


def test_old_logs_show_the_occlusion_label() -> None:
    lines = label_table([_rec(None, rule=None), _rec(None, coop=False, rule="access")])
    assert "| occlusion | 1 | 1 | 1 | not recorded |" in lines
    assert "| access | 1 | 0 | 1 | 1 |" in lines


def test_section_is_empty_without_cooperation_and_lists_the_counterfactual() -> None:
    assert cooperation_section([_rec(None, coop=False, pushes=0)]) == []
    text = "\n".join(cooperation_section([_rec(None, no_push=True, success=False)]))
    assert "## Cooperation: single shot and closed loop" in text
    assert "| single | 1 | 1/1 | 0/1 | 1/1 |" in text  # the approach alone would have done it


def test_results_rows_are_named_one_line_per_row_and_protocol() -> None:
    lines = protocol_table([("asp-gt", [_rec(None)]), ("asp-closed-gt", [_rec("closed", pushes=2)])])
    assert lines[0].startswith("| row | protocol |")
    assert any(line.startswith("| asp-gt | single | 1/1 |") for line in lines)
    assert any(line.startswith("| asp-closed-gt | closed | 1/1 | 2.00 | 2.00 |") for line in lines)


def test_the_aim_table_lists_the_looks_around_an_approach() -> None:
    rec = _rec("closed")
    rec["execution"]["loop"]["aims"] = [{"at": "max_pushes", "chosen": "tilt15_below"}, {"at": "after_approach",
                                                                                        "chosen": None}]
    text = "\n".join(cooperation_section([rec, _rec("closed", coop=False, pushes=0)]))
    assert "| closed | 1 | 1 | 2 | 1/2 | 1/1 | 1/1 |" in text and "re-aimed approach ran" in text
    assert "re-aimed" not in "\n".join(cooperation_section([_rec("closed")]))  # no aim, no table
