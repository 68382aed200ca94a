"""The results rows: which campaigns, how many trials, paired rows, the RB-Y1 skip, provenance."""

from __future__ import annotations

from pathlib import Path

import pytest

from agrilogic.eval.results.rows import (
    Row,
    Settings,
    all_rows,
    campaign_argv,
    git_commit,
    machine,
    new_records,
    robot_missing,
    select_rows,
    shown_command,
    with_trials,
    work_dir,
)


def test_every_planner_times_every_perception_plus_rby1() -> None:
    rows = all_rows()
    keys = [r.key for r in rows]
    for planner in ("rules", "asp", "llm-choices", "llm-free"):
        for perception in ("gt", "sgdet-noise", "sgg"):
            assert f"{planner}-{perception}" in keys
    assert {"rules-rby1", "asp-rby1"} <= set(keys)
    assert all(r.trials >= 100 for r in rows if r.kind in ("rules", "asp"))
    assert all(r.trials >= 50 for r in rows if r.kind == "llm")
    assert keys.index("asp-rby1") < keys.index("llm-choices-gt") < keys.index("llm-free-gt")  # cheap rows first
    assert {r.trials for r in all_rows(quick=True)} == {10}
    assert {r.trials for r in with_trials(rows, 3)} == {3}


def test_paired_rows_share_one_campaign_and_only_runs_what_was_chosen(tmp_path: Path) -> None:
    rows = all_rows()
    both = campaign_argv(rows[0], rows, tmp_path, Settings())
    assert both[both.index("--planner") + 1] == "rules,asp" and both[both.index("--trials") + 1] == "100"
    alone = select_rows(rows, ["rules-gt"])
    argv = campaign_argv(alone[0], alone, tmp_path, Settings(jobs=1))
    assert argv[argv.index("--planner") + 1] == "rules"
    assert argv[argv.index("--out") + 1] == str(tmp_path / "rules-asp_gt")
    for flag, value in (("--mix", "paper"), ("--seed", "0"), ("--width", "640"), ("--jobs", "1")):
        assert argv[argv.index(flag) + 1] == value
    llm = next(r for r in rows if r.key == "llm-free-sgg")
    argv = campaign_argv(llm, rows, tmp_path, Settings())
    assert argv[argv.index("--decoding") + 1] == "free" and argv[argv.index("--perception") + 1] == "sgg"
    assert not llm.oracle  # the oracle replay of the slow llm rows is off in a full run


def test_unknown_rows_are_refused_with_the_list() -> None:
    with pytest.raises(ValueError, match="no row 'rules-xyz' .*rules-gt"):
        select_rows(all_rows(), ["rules-gt,rules-xyz"])


def test_rby1_rows_skip_when_the_urdf_is_absent() -> None:
    rows = [r for r in all_rows() if r.robot]
    present = (work_dir() / rows[0].robot).is_file() if rows[0].robot else False
    assert (robot_missing(rows[0]) is None) == present
    fake = Row("x", "rules", "c", ("--planner", "rules"), "gt", 1, robot="../nowhere/robot.urdf")
    assert "absent" in (robot_missing(fake) or "")


def test_provenance_names_no_paths(tmp_path: Path) -> None:
    m = machine()
    assert m["cores"] >= 1 and m["cpu"]
    assert git_commit() != ""
    shown = shown_command(["campaign", "--out", str(tmp_path / "c"), "--robot", "../shared/r.urdf"], tmp_path)
    assert shown == "agrilogic campaign --out OUT/c --robot ../shared/r.urdf"
    inside = shown_command(["--out", str(work_dir() / "runs" / "results" / "full" / "c")], tmp_path)
    assert inside == "agrilogic --out runs/results/full/c"


def test_paths_are_relative_to_the_current_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert work_dir() == tmp_path.resolve()
    assert shown_command(["--out", str(tmp_path / "runs" / "x")], tmp_path / "elsewhere") == "agrilogic --out runs/x"
    (tmp_path / "robot.urdf").write_text("<robot/>")
    mine = Row("x", "rules", "c", ("--planner", "rules"), "gt", 1, robot="robot.urdf")
    assert robot_missing(mine) is None


def test_closed_loop_rows_run_asp_with_loop_closed_beside_the_single_shot_rows(tmp_path: Path) -> None:
    rows = all_rows()
    closed = {r.key: r for r in rows if r.loop == "closed"}
    assert set(closed) == {"asp-closed-gt", "asp-closed-sgg", "asp-closed-rby1", "asp-closed-sgg-always"}
    assert closed["asp-closed-rby1"].robot and closed["asp-closed-sgg"].perception == "sgg"
    argv = campaign_argv(closed["asp-closed-gt"], rows, tmp_path, Settings())
    assert argv[argv.index("--loop") + 1] == "closed" and argv[argv.index("--planner") + 1] == "asp"
    assert argv[argv.index("--at-max-pushes") + 1] == "withdraw" and "--push-direction" not in argv  # ranked
    assert argv[argv.index("--out") + 1] == str(tmp_path / "asp-closed_gt")
    single = campaign_argv(next(r for r in rows if r.key == "asp-gt"), rows, tmp_path, Settings())
    assert "--loop" not in single and "--at-max-pushes" not in single  # the paper's single shot


def test_always_rows_look_twice_under_sgg_in_their_own_campaign(tmp_path: Path) -> None:
    rows = all_rows()
    always = {r.key: r for r in rows if r.second_view is not None}
    assert set(always) == {"rules-sgg-always", "asp-sgg-always", "asp-closed-sgg-always"}
    assert {r.perception for r in always.values()} == {"sgg"}
    closed = campaign_argv(always["asp-closed-sgg-always"], rows, tmp_path, Settings())
    assert closed[closed.index("--second-view") + 1] == "always" and closed[closed.index("--loop") + 1] == "closed"
    argv = campaign_argv(always["asp-sgg-always"], rows, tmp_path, Settings())
    assert argv[argv.index("--second-view") + 1] == "always" and argv[argv.index("--planner") + 1] == "rules,asp"
    assert argv[argv.index("--out") + 1] == str(tmp_path / "rules-asp_sgg-always")  # not the one-look folder
    one_look = campaign_argv(next(r for r in rows if r.key == "asp-sgg"), rows, tmp_path, Settings())
    assert "--second-view" not in one_look  # the paper looks once


def test_cart_rows_park_for_the_push_in_their_own_campaign(tmp_path: Path) -> None:
    rows = all_rows()
    cart = {r.key: r for r in rows if r.cart != "reach"}
    assert set(cart) == {"rules-gt-cart", "asp-gt-cart", "rules-sgg-cart", "asp-sgg-cart"}
    argv = campaign_argv(cart["asp-gt-cart"], rows, tmp_path, Settings())
    assert argv[argv.index("--cart") + 1] == "push" and argv[argv.index("--perception") + 1] == "gt"
    assert argv[argv.index("--out") + 1] == str(tmp_path / "rules-asp_gt-cart")  # not the reach rows' folder
    assert "--second-view" not in argv and "--loop" not in argv
    for key in ("asp-gt", "asp-sgg", "asp-sgg-always", "asp-closed-gt"):
        assert "--cart" not in campaign_argv(next(r for r in rows if r.key == key), rows, tmp_path, Settings())


def test_new_records_come_from_the_log_or_the_campaigns_closing_line() -> None:
    assert new_records({"new_records": 7}) == 7
    tail = ["run/trials.jsonl: 12 new record(s), 188 already there, 200 in all (rules, asp) in 9.0 s",
            "  report: agrilogic report run"]
    assert new_records({"tail": tail}) == 12
    assert new_records({"tail": ["internal error: boom"]}) is None and new_records({}) is None
