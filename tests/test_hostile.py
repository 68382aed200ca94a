"""Hostile input (issue #16): a scene, a plan or a rules file that tries to reach the ASP program,
break the parser or escape as an internal error. Every case of the issue, through the CLI
in-process, plus the property: random unicode in every free-text field of a scene never changes
the FACT program beyond those fields and never changes a plan's verdict."""

from __future__ import annotations

import copy
import json
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest
from clingo import ast
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from agrilogic.errors import AgrilogicError, SceneError
from agrilogic.facts import FactSet, build_facts, parse_program
from agrilogic.jsonio import bad_text
from agrilogic.planners.rules import RulePlanner
from agrilogic.scene import SCENE_ID_MAX, scene_from_json
from agrilogic.verify import Verifier

ROOT = Path(__file__).resolve().parents[1]
FIG4 = ROOT / "examples" / "fig4_leaf_occlusion.json"
FIG4_PLAN = ROOT / "examples" / "fig4_leaf_occlusion.plan.json"
BROKEN = Path(__file__).resolve().parent / "fixtures" / "broken"
INJECTION = BROKEN / "scene_id_newline_atoms.json"

Cli = Callable[..., SimpleNamespace]


def program(statements: Any) -> list[str]:
    """The statements as text, comments left out (clingo's AST keeps them as Comment nodes)."""
    return [str(s) for s in statements if s.ast_type != ast.ASTType.Comment]


def one_line_error(res: SimpleNamespace, *fragments: str) -> None:
    assert res.rc == 2, (res.rc, res.out, res.err)
    assert res.out == ""
    assert res.err.count("\n") == 1 and res.err.startswith("agrilogic: error: "), res.err
    assert "Traceback" not in res.err
    for frag in fragments:
        assert frag in res.err, (frag, res.err)


# ---------------------------------------------------------------------------
# The scene's free text and the ASP program
# ---------------------------------------------------------------------------
def test_the_issues_injection_no_longer_plans_on_object_99(cli: Cli, tmp_path: Path) -> None:
    one_line_error(cli("plan", INJECTION), "scene_id: must be 1-128 characters")
    plan_99 = {"task": "harvest", "target_id": 99, "cooperation": False,
               "actions": [{"primitive": "approach", "arm": "primary", "object_id": 99}]}
    path = tmp_path / "p99.json"
    path.write_text(json.dumps(plan_99), encoding="utf-8")
    one_line_error(cli("check", INJECTION, path), "scene_id")


@pytest.mark.parametrize("name", ["scene_id_include.json", "scene_id_include_inline.json", "scene_id_script.json",
                                  "scene_id_nul.json", "scene_id_too_long.json", "scene_id_dotdot.json"])
@pytest.mark.parametrize("command", ["facts", "plan"])
def test_hostile_scene_ids_are_one_line_errors(cli: Cli, name: str, command: str) -> None:
    one_line_error(cli(command, BROKEN / name), str(BROKEN / name), "scene_id")


@pytest.mark.parametrize("scene_id", ["a", "sim-000001", "IMG_2044.v2:left+crop", "_x", "A" * SCENE_ID_MAX])
def test_the_documented_scene_id_characters_are_accepted(b: SimpleNamespace, scene_id: str) -> None:
    assert scene_from_json(b.scene([b.fruit(1, "red")], scene_id=scene_id)).scene_id == scene_id


@pytest.mark.parametrize(("file_name", "scene_id"), [
    ("my scene (1).json", "my_scene__1_"), ("..json", "scene"), ("-x.json", "x"), ("漢字.json", "__"),
])
def test_a_scene_without_id_takes_a_cleaned_file_name(b: SimpleNamespace, file_name: str, scene_id: str) -> None:
    raw = {"objects": [b.fruit(1, "red")]}
    assert scene_from_json(raw, f"/tmp/{file_name}").scene_id == scene_id


def test_the_fact_program_is_exactly_its_atoms() -> None:
    facts = build_facts(scene_from_json(json.loads(FIG4.read_text()), str(FIG4)))
    assert [str(s) for s in facts.statements][1:] == [f"{a}." for a in facts.atoms()]
    assert program(parse_program(facts.to_asp())) == [str(s) for s in facts.statements]


def test_a_fact_set_refuses_an_id_that_could_leave_its_comment() -> None:
    facts = build_facts(scene_from_json(json.loads(FIG4.read_text()), str(FIG4)))
    with pytest.raises(SceneError, match="scene_id"):
        FactSet("x\nobj(99,fruit).", facts.objects, facts.relations, facts.gates)


@pytest.mark.parametrize(("name", "where"), [
    ("nul_in_extra.json", "scene.image"), ("control_in_key.json", "(key)"), ("lone_surrogate.json", "scene.image"),
])
def test_control_characters_anywhere_in_a_scene_are_one_line_errors(cli: Cli, name: str, where: str) -> None:
    one_line_error(cli("facts", BROKEN / name), where)


# ---------------------------------------------------------------------------
# Numbers: NaN, Infinity, integers out of range
# ---------------------------------------------------------------------------
PLAN_CASES = [
    ("plan_nan_displacement.json", 1, "wrong_type", "plan.actions[0].displacement: NaN is not a number"),
    ("plan_nan_target.json", 1, "wrong_type", "plan.target_id: NaN is not a number"),
    ("plan_infinite_displacement.json", 1, "out_of_range", "plan.actions[0].displacement"),
    ("plan_big_id.json", 1, "out_of_range", "plan.target_id"),
    ("plan_nul_token.json", 1, "wrong_type", "plan.evidence.attributes[0][1]: string contains a NUL"),
    ("plan_huge_id.json", 2, None, "more than 4,300 digits"),
    ("plan_deep.json", 2, None, "nested deeper than 32 levels"),
    ("plan_not_utf8.json", 2, None, "not UTF-8 text"),
]


@pytest.mark.parametrize(("name", "rc", "code", "says"), PLAN_CASES, ids=[c[0] for c in PLAN_CASES])
def test_hostile_plans_check(cli: Cli, name: str, rc: int, code: str | None, says: str) -> None:
    path = BROKEN / name
    if rc == 2:
        one_line_error(cli("check", FIG4, path), says)
        one_line_error(cli("check", FIG4, path, "--json"), says)
        one_line_error(cli("explain", FIG4, path), says)
        one_line_error(cli("motion", FIG4, path), says)
        return
    res = cli("check", FIG4, path, "--json")
    assert res.rc == 1 and res.err == ""
    assert [(v["category"], v["code"]) for v in res.json["violations"]] == [("schema", code)]
    assert says in res.json["violations"][0]["message"]
    text = cli("check", FIG4, path)
    assert text.rc == 1 and f"schema/{code}" in text.out
    stdin = cli("check", FIG4, "-", "--json", stdin=path.read_text(encoding="utf-8"))
    assert (stdin.rc, stdin.json) == (1, res.json)
    explained = cli("explain", FIG4, path, "--minimal", "--fix")
    assert explained.rc == 1 and "Traceback" not in explained.err
    one_line_error(cli("motion", FIG4, path), "fails its JSON Schema")


def test_a_deep_plan_on_stdin_is_one_line(cli: Cli) -> None:
    one_line_error(cli("check", FIG4, "-", stdin=(BROKEN / "plan_deep.json").read_text()), "<stdin>", "nested deeper")


@pytest.mark.parametrize("name", ["huge_id.json", "big_id.json", "huge_bbox_int.json", "huge_score_int.json",
                                  "deep_nesting.json", "deep_nesting_33.json"])
@pytest.mark.parametrize("command", ["facts", "plan"])
def test_hostile_numbers_and_depth_in_scenes(cli: Cli, name: str, command: str) -> None:
    one_line_error(cli(command, BROKEN / name), str(BROKEN / name))


def test_a_scene_32_levels_deep_is_fine_and_33_is_not(b: SimpleNamespace) -> None:
    deep: list[Any] = []
    for _ in range(29):  # the scene object, the "extra" list, then 30 lists: 32 levels
        deep = [deep]
    assert scene_from_json(b.scene([b.fruit(1, "red")], extra=[deep])).extras["extra"] == [deep]
    with pytest.raises(SceneError, match=r"<scene>: scene\.extra\[0\].*nested deeper than 32"):
        scene_from_json(b.scene([b.fruit(1, "red")], extra=[[deep]]))


@pytest.mark.parametrize("value", ["1180591620717411303424", "-2147483649", "2147483648"])
def test_why_target_out_of_range(cli: Cli, value: str) -> None:
    one_line_error(cli("why", FIG4, "--task", "harvest", "--target", value), "--target", "32-bit")


@pytest.mark.parametrize("value", ["1180591620717411303424", "-1", "4294967296"])
def test_motion_seed_out_of_range(cli: Cli, value: str) -> None:
    one_line_error(cli("motion", FIG4, FIG4_PLAN, "--motion-seed", value), "--motion-seed")


# ---------------------------------------------------------------------------
# Rules files
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(("name", "fragment"), [
    ("not_utf8.lp", "not_utf8.lp:2: not UTF-8 text"),
    ("script.lp", "script.lp:2: #script blocks are not allowed"),
    ("include.lp", "include.lp:3: #include is not allowed"),
    ("nul.lp", "nul.lp:2: the line contains a NUL character"),
])
@pytest.mark.parametrize("command", ["check", "plan", "rules"])
def test_hostile_rules_files(cli: Cli, name: str, fragment: str, command: str) -> None:
    args = {"check": ["check", FIG4, FIG4_PLAN], "plan": ["plan", FIG4], "rules": ["rules"]}[command]
    one_line_error(cli(*args, "--rules", BROKEN / name), fragment)


FIG4_HALLUCINATED = ROOT / "examples" / "fig4_hallucinated.plan.json"


@pytest.mark.parametrize("name", ["show.lp", "fact.lp", "support.lp", "domain.lp"])
def test_a_rules_file_named_like_a_verifier_file_cannot_switch_it_off(cli: Cli, tmp_path: Path, name: str) -> None:
    """Issue #31 item 2: a user show.lp holding `#show harvest_near_green/1.` replaced asp/verify/show.lp
    and the hallucinated plan was "valid (0 errors)". A name never replaces; under another name the file
    is added and the verifier still rejects the plan."""
    (tmp_path / "dir").mkdir()
    (tmp_path / "dir" / name).write_text("#show harvest_near_green/1.\n", encoding="utf-8")
    one_line_error(cli("check", FIG4, FIG4_HALLUCINATED, "--rules", tmp_path / "dir"),
                   f"{tmp_path / 'dir' / name}: named like the packaged rules file asp/", "--replace-rules")
    (tmp_path / "dir" / name).rename(tmp_path / "dir" / f"my_{name}")
    res = cli("check", FIG4, FIG4_HALLUCINATED, "--rules", tmp_path / "dir")
    assert res.rc == 1 and "INVALID" in res.out.upper(), (res.rc, res.out, res.err)


def test_replacing_the_verifiers_show_lp_takes_the_flag_and_says_so(cli: Cli, tmp_path: Path) -> None:
    mine = tmp_path / "show.lp"
    mine.write_text("#show harvest_near_green/1.\n", encoding="utf-8")
    res = cli("check", FIG4, FIG4_HALLUCINATED, "--replace-rules", f"verify/show.lp={mine}")
    # the explicit act does what it says (the user's show.lp shows no violation), and says so on stderr
    assert res.rc == 0, (res.out, res.err)
    assert res.err == f"agrilogic: notice: asp/verify/show.lp is replaced by {mine} (--replace-rules)\n"


@pytest.mark.parametrize(("text", "fragment"), [
    ("#const delta_leaf = 4.\n", ":1: #const delta_leaf is already defined at asp/agronomy.lp:11 (= 3)"),
    ("#program later.\nviolation(x, 0, none, y) :- cand_task(harvest).\n",
     ":1: #program later. is refused: only the parts base/0 are grounded"),
])
@pytest.mark.parametrize("command", ["check", "plan", "rules"])
def test_rules_that_would_be_silently_idle_are_refused(cli: Cli, tmp_path: Path, text: str, fragment: str,
                                                       command: str) -> None:
    """Issue #29 item 3 and #31 item 2: a user #const of a packaged name and a check under another
    #program part were silently ignored."""
    (tmp_path / "mine.lp").write_text(text, encoding="utf-8")
    args = {"check": ["check", FIG4, FIG4_PLAN], "plan": ["plan", FIG4], "rules": ["rules"]}[command]
    one_line_error(cli(*args, "--rules", tmp_path / "mine.lp"), f"{tmp_path / 'mine.lp'}{fragment}")


def test_a_rules_folder_past_the_file_bound_is_one_line(cli: Cli, tmp_path: Path) -> None:
    """Issue #31 item 9: 10,000 rule files took 248 s, outside --solve-timeout."""
    from agrilogic.solver.rule_sources import MAX_USER_FILES

    for i in range(MAX_USER_FILES + 1):
        (tmp_path / f"r{i}.lp").write_text("", encoding="utf-8")
    one_line_error(cli("check", FIG4, FIG4_PLAN, "--rules", tmp_path), f"more than {MAX_USER_FILES} user rule files")


# ---------------------------------------------------------------------------
# Property: free text never reaches the FACT program or the verdict
# ---------------------------------------------------------------------------
HOSTILE = ["\n", "\r", "\x00", "\x07", "\ud800", "\u2028", '"', "\\", "%", "%*", "*%", ".", "#include \"/dev/zero\".",
           "#script (python)", "#end.", "obj(99,fruit).", ":- not x.", "\nscore(1,0).\n%"]
any_text = st.lists(st.one_of(st.characters(), st.sampled_from(HOSTILE)), max_size=12).map("".join)
#: Text a scene may hold (no control character): quotes, '%', '#include', newlines, any script.
printable = [h for h in HOSTILE if bad_text(h) is None]
clean_text = st.lists(st.one_of(st.characters(exclude_categories=("Cc", "Cs")), st.sampled_from(printable)),
                      max_size=12).map("".join)
free_text = st.one_of(any_text, clean_text)
scene_ids = st.one_of(any_text, st.from_regex(r"[A-Za-z0-9_][A-Za-z0-9_.:+-]{0,20}", fullmatch=True))
BASE = json.loads(FIG4.read_text(encoding="utf-8"))
PLAN = json.loads(FIG4_PLAN.read_text(encoding="utf-8"))
WRONG_PLAN = {**PLAN, "target_id": 5}


@pytest.fixture(scope="module")
def baseline(verifier: Verifier) -> SimpleNamespace:
    facts = build_facts(scene_from_json(copy.deepcopy(BASE), "<base>"))
    return SimpleNamespace(
        atoms=facts.atoms(), program=[str(s) for s in facts.statements],
        verdicts=[_verdict(verifier.check(facts, p)) for p in (PLAN, WRONG_PLAN)],
        planner=(planner := RulePlanner(verifier.rules, verifier)), plan=planner.plan(facts).plan,
    )


def _verdict(result: Any) -> tuple[bool, bool, tuple[tuple[str, str], ...]]:
    return result.valid, result.hallucination, tuple((v.code, v.message) for v in result.violations)


@settings(max_examples=300, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(scene_id=scene_ids, image=free_text, key=free_text, value=free_text, label=free_text)
def test_free_text_never_changes_facts_or_verdicts(
    baseline: SimpleNamespace, verifier: Verifier, scene_id: str, image: str, key: str, value: str, label: str
) -> None:
    raw = copy.deepcopy(BASE)
    raw.update({"scene_id": scene_id, "image": image, f"x_{key}": value})
    raw["objects"][0]["label"] = label
    raw["objects"][1][f"note {key}"] = [value, {value: label}]
    try:
        facts = build_facts(scene_from_json(raw, "<fuzz>"))
    except AgrilogicError as exc:
        event(f"rejected: {type(exc).__name__}")
        assert "\n" not in exc.one_line()
        return
    event("accepted")
    assert facts.atoms() == baseline.atoms
    assert [str(s) for s in facts.statements] == baseline.program
    assert program(parse_program(facts.to_asp())) == baseline.program  # what `facts` prints
    assert [_verdict(verifier.check(facts, p)) for p in (PLAN, WRONG_PLAN)] == baseline.verdicts
    assert baseline.planner.plan(facts).plan == baseline.plan
