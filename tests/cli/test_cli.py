"""The CLI end to end: every core command, exit codes 0/1/2, the --json shapes of the issue,
a plan on stdin, and one-line errors (never a traceback) for every broken input."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import pytest

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples"
FIG4 = EX / "fig4_leaf_occlusion.json"
FIG4_PLAN = EX / "fig4_leaf_occlusion.plan.json"
FIG4_BAD = EX / "fig4_hallucinated.plan.json"
FIG4_NOCOOP = EX / "fig4_no_cooperation.plan.json"
FIX = Path(__file__).resolve().parents[1] / "fixtures"
BROKEN = FIX / "broken"
RULES = FIX / "rules"

Cli = Callable[..., SimpleNamespace]

VIOLATION_KEYS = {"category", "severity", "code", "message", "objects", "rule"}


def _assert_check_json(js: object) -> None:
    assert isinstance(js, dict)
    assert set(js) == {"valid", "hallucination", "violations"}
    assert isinstance(js["valid"], bool) and isinstance(js["hallucination"], bool)
    for v in js["violations"]:
        assert VIOLATION_KEYS <= set(v) <= VIOLATION_KEYS | {"step", "detail"}
        assert v["category"] in {"schema", "fact", "precondition", "sequence", "feasibility"}
        assert v["severity"] in {"error", "warning"}
        assert isinstance(v["objects"], list) and all(isinstance(i, int) for i in v["objects"])
        assert isinstance(v["message"], str) and v["message"]
        assert isinstance(v["rule"], str) and v["rule"]


def _assert_one_line_error(res: SimpleNamespace) -> None:
    assert res.rc == 2, (res.rc, res.out, res.err)
    lines = res.err.splitlines()
    assert len(lines) == 1, res.err
    assert lines[0].startswith("agrilogic: error: ")
    assert "Traceback" not in res.err
    assert res.out == ""


# ---------------------------------------------------------------------------
# facts
# ---------------------------------------------------------------------------
def test_facts_formats(cli: Cli) -> None:
    asp = cli("facts", FIG4)
    assert asp.rc == 0 and asp.err == ""
    assert "obj(1,fruit).\n" in asp.out and "rel(1,occluded,2).\n" in asp.out
    assert cli("facts", FIG4, "--format", "asp").out == asp.out
    text = cli("facts", FIG4, "--format", "text")
    assert text.rc == 0 and text.out.startswith("scene fig4-leaf-occlusion\n")
    js = cli("facts", FIG4, "--format", "json")
    assert js.rc == 0 and js.json["scene_id"] == "fig4-leaf-occlusion"


def test_facts_gates_from_the_cli(cli: Cli) -> None:
    res = cli("facts", FIX / "gated.json", "--tau-det", "0.7", "--format", "json")
    assert res.rc == 0
    assert [o["id"] for o in res.json["objects"]] == [3, 7]
    assert res.json["gates"]["tau_det"] == 0.7
    assert "gates dropped" in res.err  # a note on stderr, exit still 0
    asp = cli("facts", FIX / "gated.json", "--k-rel", "0")
    assert "rel(" not in asp.out.replace("% gate", "")
    assert "over_k_rel" in asp.out


# ---------------------------------------------------------------------------
# plan
# ---------------------------------------------------------------------------
def test_plan_json_shape(cli: Cli) -> None:
    res = cli("plan", FIG4, "--planner", "rules", "--json")
    assert res.rc == 0, res.err
    js = res.json
    assert set(js) == {"planner", "plan", "verification", "trace"}
    assert js["planner"] == "rules"
    assert js["plan"] == json.loads(FIG4_PLAN.read_text())
    _assert_check_json(js["verification"])
    assert js["verification"]["valid"] is True
    assert js["trace"] == {
        "task": "harvest",
        "targets": [1],
        "rigid_occluders": [],
        "flexible_occluders": [2],
        "cooperation": True,
    }


def test_plan_text(cli: Cli) -> None:
    res = cli("plan", FIG4)
    assert res.rc == 0
    assert "decision: harvest target 1, cooperation yes" in res.out
    assert "push" in res.out and "approach" in res.out
    assert "verification: valid" in res.out
    assert "trace (Algorithm 1): task harvest" in res.out


def test_plan_consts_change_the_branch(cli: Cli) -> None:
    assert cli("plan", EX / "prune_foliage.json", "--json").json["trace"]["task"] == "prune"
    res = cli("plan", EX / "prune_foliage.json", "--json", "-c", "delta_leaf=4")
    assert res.rc == 0 and res.json["trace"]["task"] == "idle"
    res = cli("plan", EX / "thin_cluster.json", "--json", "--const", "cluster_min=4")
    assert res.json["trace"]["task"] == "idle"
    res = cli("plan", EX / "idle_nothing.json", "--json", "-c", "delta_leaf=1")
    assert res.json["trace"]["task"] == "prune" and res.json["plan"]["target_id"] == 2


def test_plan_that_fails_verification_exits_1(cli: Cli) -> None:
    # a push displacement outside the admissible range makes the baseline's own plan invalid
    res = cli("plan", FIG4, "--json", "-c", "push_displacement_mm=5")
    assert res.rc == 1
    assert res.json["verification"]["valid"] is False
    assert "push_displacement_range" in {v["code"] for v in res.json["verification"]["violations"]}


# ---------------------------------------------------------------------------
# check
# ---------------------------------------------------------------------------
def test_check_valid(cli: Cli) -> None:
    res = cli("check", FIG4, FIG4_PLAN, "--json")
    assert res.rc == 0
    _assert_check_json(res.json)
    assert res.json == {"valid": True, "hallucination": False, "violations": []}
    text = cli("check", FIG4, FIG4_PLAN)
    assert text.rc == 0 and text.out.startswith("verification: valid")


def test_check_invalid(cli: Cli) -> None:
    res = cli("check", FIG4, FIG4_BAD, "--json")
    assert res.rc == 1
    _assert_check_json(res.json)
    assert res.json["valid"] is False and res.json["hallucination"] is True
    codes = {v["code"] for v in res.json["violations"]}
    assert {"unknown_action_object", "push_after_approach"} <= codes
    for v in res.json["violations"]:
        file, line = v["rule"].rsplit(":", 1)
        assert (
            (ROOT / file).read_text().splitlines()[int(line) - 1].replace(" ", "").startswith(f"violation({v['code']},")
        )
    text = cli("check", FIG4, FIG4_BAD)
    assert text.rc == 1
    assert text.out.startswith("verification: INVALID")
    assert "fact/unknown_action_object" in text.out and "asp/verify/fact.lp:" in text.out


def test_check_warning_only_is_valid(cli: Cli) -> None:
    res = cli("check", FIG4, FIG4_NOCOOP, "--json")
    assert res.rc == 0
    assert [v["code"] for v in res.json["violations"]] == ["unpushed_flexible_occluder"]
    assert res.json["violations"][0]["severity"] == "warning"


def test_check_schema_violation_exits_1(cli: Cli, write_json: Callable[[str, object], Path]) -> None:
    plan = write_json("p.json", {"task": "harvest", "target_id": 1, "cooperation": "yes", "actions": [], "reason": "x"})
    res = cli("check", FIG4, plan, "--json")
    assert res.rc == 1
    _assert_check_json(res.json)
    assert {v["category"] for v in res.json["violations"]} == {"schema"}
    assert {"wrong_type", "extra_field"} <= {v["code"] for v in res.json["violations"]}
    assert res.json["hallucination"] is False
    not_object = write_json("q.json", [1, 2])
    assert cli("check", FIG4, not_object).rc == 1


@pytest.mark.parametrize("command", ["check", "explain"])
def test_plan_from_stdin(cli: Cli, command: str) -> None:
    good = cli(command, FIG4, "-", "--json", stdin=FIG4_PLAN.read_text())
    assert good.rc == 0 and good.json["valid"] is True
    bad = cli(command, FIG4, "-", "--json", stdin=FIG4_BAD.read_text())
    assert bad.rc == 1 and bad.json["valid"] is False


def test_malformed_plan_on_stdin(cli: Cli) -> None:
    res = cli("check", FIG4, "-", stdin='{"task": "harvest",')
    _assert_one_line_error(res)
    assert "<stdin>:1:" in res.err and "malformed JSON" in res.err


def test_check_with_replaced_and_extra_rules(cli: Cli) -> None:
    mine = RULES / "override" / "precondition.lp"
    res = cli("check", FIG4, FIG4_PLAN, "--json", "--replace-rules", f"verify/precondition.lp={mine}")
    assert res.rc == 1
    (hit,) = [v for v in res.json["violations"] if v["code"] == "no_push_policy"]
    assert hit["rule"].startswith(str(mine) + ":")
    assert res.err == f"agrilogic: notice: asp/verify/precondition.lp is replaced by {mine} (--replace-rules)\n"
    # a name alone replaces nothing: a --rules file named like a packaged one is one line, exit 2
    res = cli("check", FIG4, FIG4_PLAN, "--json", "--rules", RULES / "override_dir")
    assert res.rc == 2 and res.out == "" and "--replace-rules verify/precondition.lp=" in res.err
    # the extra check does not fire on one push, the packaged checks still run
    res = cli("check", FIG4, FIG4_BAD, "--json", "--rules", RULES / "extra")
    assert res.rc == 1 and "too_many_pushes" not in {v["code"] for v in res.json["violations"]}
    assert "unknown_action_object" in {v["code"] for v in res.json["violations"]}


# ---------------------------------------------------------------------------
# explain
# ---------------------------------------------------------------------------
def test_explain(cli: Cli) -> None:
    bad = cli("explain", FIG4, FIG4_BAD)
    assert bad.rc == 1
    assert "plan is INVALID" in bad.out and "== fact ==" in bad.out and "== sequence ==" in bad.out
    assert "rule at asp/verify/fact.lp:" in bad.out
    assert "missing FACT: attr(4,flexible)" in bad.out
    good = cli("explain", FIG4, FIG4_PLAN)
    assert good.rc == 0 and "plan is VALID" in good.out and "rests on these FACTs" in good.out
    js = cli("explain", FIG4, FIG4_BAD, "--json")
    assert js.rc == 1 and js.json["valid"] is False and "fact" in js.json["categories"]


# ---------------------------------------------------------------------------
# rules and schema
# ---------------------------------------------------------------------------
def test_rules_listing(cli: Cli, rules: object) -> None:
    res = cli("rules", "--json")
    assert res.rc == 0
    rows = res.json
    assert isinstance(rows, list) and rows
    for row in rows:
        assert set(row) == {"code", "category", "severity", "message", "rules"}
    assert {r["code"] for r in rows} == set(rules.checks())  # type: ignore[attr-defined]
    text = cli("rules")
    assert text.rc == 0
    for row in rows:
        assert row["code"] in text.out
        assert row["rules"][0] in text.out


def test_rules_listing_with_extra(cli: Cli) -> None:
    res = cli("rules", "--json", "--rules", RULES / "extra" / "one_push_only.lp")
    (row,) = [r for r in res.json if r["code"] == "too_many_pushes"]
    assert row["category"] == "sequence" and row["rules"] == [f"{RULES / 'extra' / 'one_push_only.lp'}:6"]


def test_rules_loaded_lists_the_files_in_force(cli: Cli) -> None:
    extra = RULES / "extra" / "one_push_only.lp"
    mine = RULES / "override" / "precondition.lp"
    res = cli("rules", "--loaded", "--json", "--rules", extra, "--replace-rules", f"verify/precondition.lp={mine}")
    assert res.rc == 0
    rows = {r["file"]: r for r in res.json}
    assert rows["asp/verify/fact.lp"]["origin"] == "packaged" and "verify" in rows["asp/verify/fact.lp"]["programs"]
    assert "asp/verify/precondition.lp" not in rows
    assert rows[str(mine)] == {"file": str(mine), "origin": "replacement", "replaces": "asp/verify/precondition.lp",
                               "programs": rows["asp/verify/fact.lp"]["programs"]}
    assert rows[str(extra)]["origin"] == "user" and rows[str(extra)]["replaces"] is None
    assert "verify" in rows[str(extra)]["programs"] and "baseline" not in rows[str(extra)]["programs"]
    text = cli("rules", "--loaded", "--rules", extra, "--replace-rules", f"verify/precondition.lp={mine}")
    lines = text.out.splitlines()
    assert "packaged     asp/domain.lp" in lines
    assert f"replacement  {mine}  (replaces asp/verify/precondition.lp)" in lines
    assert lines[-1] == f"user         {extra}"  # the added files after the packaged ones
    assert len(lines) == len(res.json)
    assert cli("rules", "--loaded").out.count("packaged ") == len(list((ROOT / "asp").rglob("*.lp")))


@pytest.mark.parametrize("which", ["plan", "scene"])
def test_schema_command(cli: Cli, which: str) -> None:
    res = cli("schema", which)
    assert res.rc == 0
    assert res.out == (ROOT / "agrilogic" / "schemas" / f"{which}.schema.json").read_text()
    assert res.json["$id"].endswith(f"{which}.schema.json")


# ---------------------------------------------------------------------------
# Unusable input: one line on stderr, exit 2, no traceback
# ---------------------------------------------------------------------------
BROKEN_SCENES = sorted(p.name for p in BROKEN.glob("*.json") if not p.name.startswith("plan_"))


@pytest.mark.parametrize("name", BROKEN_SCENES)
def test_broken_scene(cli: Cli, name: str) -> None:
    res = cli("facts", BROKEN / name)
    _assert_one_line_error(res)
    assert str(BROKEN / name) in res.err
    _assert_one_line_error(cli("check", BROKEN / name, FIG4_PLAN, "--json"))


@pytest.mark.parametrize("command", ["plan", "explain"])
def test_broken_scene_other_commands(cli: Cli, command: str) -> None:
    args = [command, BROKEN / "duplicate_ids.json"] + ([FIG4_PLAN] if command == "explain" else [])
    _assert_one_line_error(cli(*args))


@pytest.mark.parametrize("command", ["check", "explain"])
def test_broken_plan_file(cli: Cli, command: str) -> None:
    res = cli(command, FIG4, BROKEN / "plan_malformed.json")
    _assert_one_line_error(res)
    assert f"{BROKEN / 'plan_malformed.json'}:3:" in res.err


@pytest.mark.parametrize(
    ("name", "fragment"),
    [
        ("syntax_error.lp", "syntax_error.lp:3: "),
        ("missing_kind.lp", "missing_kind.lp:2: "),
        ("unsafe.lp", "unsafe.lp:2: "),
    ],
)
@pytest.mark.parametrize("command", ["check", "plan", "rules"])
def test_broken_rules(cli: Cli, name: str, fragment: str, command: str) -> None:
    if command == "check":
        res = cli("check", FIG4, FIG4_PLAN, "--rules", BROKEN / name)
    elif command == "plan":
        res = cli("plan", FIG4, "--rules", BROKEN / name)
    else:
        if name == "unsafe.lp":
            pytest.skip("a grounding error shows only when the rules are solved")
        res = cli("rules", "--rules", BROKEN / name)
    _assert_one_line_error(res)
    assert fragment in res.err


@pytest.mark.parametrize("const", ["delta_leaf", "Delta=3", "x=1.5", "x=Abc"])
@pytest.mark.parametrize("command", ["plan", "check"])
def test_bad_const(cli: Cli, const: str, command: str) -> None:
    args = ["plan", FIG4] if command == "plan" else ["check", FIG4, FIG4_PLAN]
    res = cli(*args, "-c", const)
    _assert_one_line_error(res)
    assert "bad constant" in res.err


@pytest.mark.parametrize(
    "args",
    [
        ["facts", "/nonexistent/scene.json"],
        ["check", str(FIG4), "/nonexistent/plan.json"],
        ["check", str(FIG4), str(FIG4_PLAN), "--rules", "/nonexistent/dir"],
        ["facts", str(FIG4), "--tau-det", "1.5"],
        ["facts", str(FIG4), "--k-rel", "-1"],
    ],
    ids=["scene", "plan", "rules", "tau", "k"],
)
def test_missing_or_bad_inputs(cli: Cli, args: list[str]) -> None:
    _assert_one_line_error(cli(*args))


def test_usage_errors_exit_2(cli: Cli) -> None:
    assert cli("facts").rc == 2
    assert cli("check", FIG4).rc == 2
    assert cli("schema", "robot").rc == 2
    assert cli("facts", FIG4, "--format", "yaml").rc == 2
    res = cli("nonsense-command")
    assert res.rc == 2 and "Traceback" not in res.err


# ---------------------------------------------------------------------------
# A real process
# ---------------------------------------------------------------------------
def _run(*args: str | Path, stdin: str | None = None) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "AGRILOGIC_DEBUG"}
    return subprocess.run(
        [sys.executable, "-m", "agrilogic", *map(str, args)],
        input=stdin,
        capture_output=True,
        text=True,
        timeout=120,
        cwd=Path(__file__).resolve().parents[1],
        env=env,
        check=False,
    )


def test_subprocess_end_to_end() -> None:
    ok = _run("check", FIG4, "-", "--json", stdin=FIG4_PLAN.read_text())
    assert ok.returncode == 0, ok.stderr
    assert json.loads(ok.stdout) == {"valid": True, "hallucination": False, "violations": []}
    bad = _run("check", FIG4, FIG4_BAD, "--json")
    assert bad.returncode == 1
    _assert_check_json(json.loads(bad.stdout))
    broken = _run("facts", BROKEN / "nan_bbox.json")
    assert broken.returncode == 2
    assert broken.stdout == ""
    assert broken.stderr.count("\n") == 1 and broken.stderr.startswith("agrilogic: error: ")
    assert "Traceback" not in broken.stderr


def test_console_script_is_installed() -> None:
    script = Path(sys.executable).parent / "agrilogic"
    if not script.exists():
        pytest.skip("no console script next to this interpreter")
    res = subprocess.run([str(script), "schema", "plan"], capture_output=True, text=True, timeout=120, check=False)
    assert res.returncode == 0 and json.loads(res.stdout)["type"] == "object"


# ---------------------------------------------------------------------------
# Known bugs, seen from the command line
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["bad_category.lp", "bad_template.lp"])
def test_bad_user_check_is_unusable_input(cli: Cli, name: str) -> None:
    res = cli("check", FIG4, FIG4_PLAN, "--rules", BROKEN / name)
    _assert_one_line_error(res)
    assert name in res.err


def test_keyword_evidence_token_is_an_invalid_plan(cli: Cli, write_json: Callable[[str, object], Path]) -> None:
    plan = json.loads(FIG4_PLAN.read_text())
    plan["evidence"]["attributes"].append([1, "not"])
    res = cli("check", FIG4, write_json("p.json", plan), "--json")
    assert res.rc == 1 and res.json["hallucination"] is True
