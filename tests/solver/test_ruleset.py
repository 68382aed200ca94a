"""agrilogic.solver.ruleset: the programs built from the rule files, ``--rules`` additions and
``--replace-rules`` replacements, ``-c`` constants and a missing rules path. (Which files are in
force and their bounds: test_rule_sources.py. What each check means:
test_check_docs.py; parsing errors: test_rule_parse.py; grounding: test_grounding.py.)"""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from agrilogic.errors import RulesError
from agrilogic.planners.rules import RulePlanner
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier

FIX = Path(__file__).resolve().parents[1] / "fixtures"
EXAMPLES = FIX.parents[1] / "examples"
BROKEN = FIX / "broken"
OVERRIDE = FIX / "rules" / "override" / "precondition.lp"
OVERRIDE_DIR = FIX / "rules" / "override_dir"
REPLACE_PRECONDITION = f"verify/precondition.lp={OVERRIDE}"
EXTRA = FIX / "rules" / "extra" / "one_push_only.lp"


def _push(j: int) -> dict[str, Any]:
    return {"primitive": "push", "arm": "secondary", "object_id": j, "displacement": 0.08}


def _app(i: int) -> dict[str, Any]:
    return {"primitive": "approach", "arm": "primary", "object_id": i}


def _plan(task: str, target: int | None, coop: bool, actions: list[dict[str, Any]]) -> dict[str, Any]:
    return {"task": task, "target_id": target, "cooperation": coop, "actions": actions}


TWO_PUSHES = _plan("harvest", 1, True, [_push(2), _push(3), _app(1)])


# ---------------------------------------------------------------------------
# The packaged rules
# ---------------------------------------------------------------------------
def test_program_groups(rules: RuleSet) -> None:
    verify = {f.name for f in rules.program("verify")}
    assert "domain.lp" in verify
    assert {"verify/fact.lp", "verify/precondition.lp", "verify/sequence.lp"} <= verify
    assert "baseline.lp" not in verify
    baseline = {f.name for f in rules.program("baseline")}
    assert {"domain.lp", "baseline.lp"} <= baseline
    assert not any(n.startswith("verify/") for n in baseline)


# ---------------------------------------------------------------------------
# Overrides and additions
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["verify/precondition.lp", "asp/verify/precondition.lp"])
def test_replace_rules_replaces_the_packaged_file(two_leaves: Any, one_push: dict[str, Any], name: str) -> None:
    rules = RuleSet.load(replace=[f"{name}={OVERRIDE}"])
    checks = rules.checks()
    assert "no_push_policy" in checks
    assert "coop_without_push" not in checks  # the packaged precondition.lp is gone
    assert "push_not_occluder" not in checks
    assert "missing_approach" in checks  # the other packaged files stay
    assert "unknown_target" in checks
    names = [f.name for f in rules.program("verify")]
    assert names.count("verify/precondition.lp") == 1
    (replaced,) = [f for f in rules.program("verify") if f.name == "verify/precondition.lp"]
    assert replaced.path.resolve() == OVERRIDE.resolve()
    assert replaced.origin == "replacement" and replaced.replaces == "asp/verify/precondition.lp"

    v = Verifier(rules)
    r = v.check(two_leaves, one_push)
    (hit,) = [x for x in r.violations if x.code == "no_push_policy"]
    assert not r.valid
    assert hit.step == 1 and hit.objects == (2,)
    assert "step 1" in hit.message and "2" in hit.message
    file, line = hit.rule.rsplit(":", 1)
    assert Path(file).resolve() == replaced.path.resolve()
    assert Path(file).read_text().splitlines()[int(line) - 1].startswith("violation(no_push_policy,")
    # cooperation true without a push is no longer checked
    r2 = v.check(two_leaves, _plan("harvest", 1, True, [_app(1)]))
    assert "coop_without_push" not in {x.code for x in r2.violations}
    assert r2.valid


@pytest.mark.parametrize("source", [OVERRIDE, OVERRIDE_DIR, OVERRIDE_DIR / "verify"], ids=["file", "dir", "subdir"])
def test_a_rules_file_named_like_a_packaged_one_is_refused(source: Path) -> None:
    """Issue #31 item 2: a name never replaces a packaged file (it used to, without a word)."""
    with pytest.raises(RulesError) as info:
        RuleSet.load([source])
    message = info.value.one_line()
    assert "precondition.lp: named like the packaged rules file asp/verify/precondition.lp" in message
    assert "--replace-rules verify/precondition.lp=" in message


def test_a_user_show_lp_cannot_switch_the_verifier_off(tmp_path: Path, b: SimpleNamespace) -> None:
    """The issue's case: a user show.lp holding only another #show. Named show.lp it is refused;
    under another name it is added, and the verifier still reads its violations."""
    scene = b.facts_of(json.loads((EXAMPLES / "fig4_leaf_occlusion.json").read_text(encoding="utf-8")))
    plan = json.loads((EXAMPLES / "fig4_hallucinated.plan.json").read_text(encoding="utf-8"))
    (tmp_path / "named" / "show.lp").parent.mkdir()
    (tmp_path / "named" / "show.lp").write_text("#show harvest_near_green/1.\n", encoding="utf-8")
    with pytest.raises(RulesError, match="named like the packaged rules file asp/verify/show.lp"):
        RuleSet.load([tmp_path / "named"])
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "my_show.lp").write_text("#show harvest_near_green/1.\n", encoding="utf-8")
    added = RuleSet.load([tmp_path / "other"])
    assert [f.origin for f in added.files if f.path.name == "my_show.lp"] == ["user"]
    assert {f.name for f in added.program("verify")} >= {"verify/show.lp", f"user/{tmp_path / 'other' / 'my_show.lp'}"}
    result = Verifier(added).check(scene, plan)
    assert not result.valid and result.hallucination


def test_extra_file_adds_a_check_that_fires(rules: RuleSet, two_leaves: Any, one_push: dict[str, Any]) -> None:
    extended = RuleSet.load([EXTRA])
    checks = extended.checks()
    assert set(rules.checks()) < set(checks)
    info = checks["too_many_pushes"]
    assert info.category == "sequence" and info.severity == "error"
    assert info.locations == (f"{EXTRA}:6",)
    assert EXTRA.read_text().splitlines()[5].startswith("violation(too_many_pushes,")

    v = Verifier(extended)
    bad = v.check(two_leaves, TWO_PUSHES)
    (hit,) = [x for x in bad.violations if x.code == "too_many_pushes"]
    assert not bad.valid and not bad.hallucination
    assert hit.category == "sequence"
    assert hit.rule == f"{EXTRA}:6"
    assert "max(1)" in hit.message
    # the packaged verifier accepts the same plan; one push passes the user check
    assert Verifier(rules).check(two_leaves, TWO_PUSHES).valid
    assert "too_many_pushes" not in {x.code for x in v.check(two_leaves, one_push).violations}
    # a user check joins the verifier, not the rule baseline
    assert not any(f.path == EXTRA for f in extended.program("baseline"))
    assert any(f.path == EXTRA for f in extended.program("verify"))


def test_replacement_and_extra_together(two_leaves: Any) -> None:
    rules = RuleSet.load([EXTRA], replace=[REPLACE_PRECONDITION])
    codes = {x.code for x in Verifier(rules).check(two_leaves, TWO_PUSHES).violations}
    assert {"no_push_policy", "too_many_pushes"} <= codes


def test_replacement_of_the_baseline(tmp_path: Path, b: SimpleNamespace) -> None:
    (tmp_path / "always_idle.lp").write_text(
        "% always idle (a user replacement of the baseline)\n"
        "alg_task(idle).\n"
        "default_push_mm(80).\npush_displacement(80).\n"
        "#show alg_task/1.\n#show default_push_mm/1.\n#show push_displacement/1.\n"
    )
    rules = RuleSet.load(replace=[f"baseline.lp={tmp_path / 'always_idle.lp'}"])
    facts = b.facts_of(b.scene([b.fruit(1, "red")]))
    trace, plan = RulePlanner(rules).decide(facts)
    assert trace.task == "idle" and plan.target_id is None


# ---------------------------------------------------------------------------
# Errors: file:line, typed, one line
# ---------------------------------------------------------------------------
def test_missing_rules_path() -> None:
    with pytest.raises(RulesError) as info:
        RuleSet.load(["/nonexistent/rules.lp"])
    assert "/nonexistent/rules.lp" in str(info.value)


@pytest.mark.parametrize("const", ["delta_leaf", "delta_leaf=", "Delta=3", "x=1.5", "x=Abc", "=3", "x=3 4",
                                   "mode=fast", "delta_leaf=abc", "delta_leaf=4294967299"])
def test_bad_constant(const: str) -> None:
    with pytest.raises(RulesError) as info:
        RuleSet.load(consts=[const])
    assert repr(const.strip()) in str(info.value) or const in str(info.value)


@pytest.mark.parametrize("const", ["delta_leaf=4", "cluster_min=-1", " max_actions=3 "])
def test_good_constant(const: str) -> None:
    assert RuleSet.load(consts=[const]).consts == (const.strip(),)


# ---------------------------------------------------------------------------
# Rules are explicit (issue #29 item 3, issue #31 item 2): #const and #program
# ---------------------------------------------------------------------------
def test_a_user_const_of_a_packaged_name_is_refused_not_ignored(tmp_path: Path) -> None:
    """A --rules file holding only ``#const delta_leaf = 4.`` used to be ignored silently."""
    (tmp_path / "thresholds.lp").write_text("% my threshold\n#const delta_leaf = 4.\n", encoding="utf-8")
    with pytest.raises(RulesError) as info:
        RuleSet.load([tmp_path])
    message = info.value.one_line()
    assert message.startswith(f"{tmp_path / 'thresholds.lp'}:2: #const delta_leaf is already defined at "
                              "asp/agronomy.lp:11 (= 3)")
    assert "-c delta_leaf=VALUE, or replace that file with --replace-rules agronomy.lp=FILE" in message


def test_a_user_const_of_its_own_is_kept_and_c_sets_it(tmp_path: Path, two_leaves: Any) -> None:
    (tmp_path / "cap.lp").write_text(
        "#const my_cap = 1.\n"
        "violation(over_cap, 0, none, n(N)) :- N = #count { K : cand_action(K, push, _, _) }, N > my_cap.\n"
        'violation_kind(over_cap, sequence, error, "more than my_cap pushes: {detail}").\n', encoding="utf-8")
    plan = _plan("harvest", 1, True, [_push(2), _push(3), _app(1)])
    assert "over_cap" in {v.code for v in Verifier(RuleSet.load([tmp_path])).check(two_leaves, plan).violations}
    relaxed = RuleSet.load([tmp_path], consts=["my_cap=2"])
    assert "over_cap" not in {v.code for v in Verifier(relaxed).check(two_leaves, plan).violations}


def test_two_user_files_defining_one_const_are_refused(tmp_path: Path) -> None:
    (tmp_path / "a.lp").write_text("#const my_cap = 1.\n", encoding="utf-8")
    (tmp_path / "b.lp").write_text("#const my_cap = 2.\n", encoding="utf-8")
    with pytest.raises(RulesError, match=r"b\.lp:1: #const my_cap is already defined at .*a\.lp:1 \(= 1\)"):
        RuleSet.load([tmp_path])


def test_a_replacement_defines_the_consts_of_the_file_it_replaces(tmp_path: Path) -> None:
    from agrilogic.solver.ruleset import packaged_dir

    text = (packaged_dir() / "agronomy.lp").read_text(encoding="utf-8")
    assert "#const delta_leaf = 3." in text
    mine = tmp_path / "agronomy4.lp"
    mine.write_text(text.replace("#const delta_leaf = 3.", "#const delta_leaf = 4."), encoding="utf-8")
    rules = RuleSet.load(replace=[f"agronomy.lp={mine}"])
    from agrilogic.solver import consts
    known = consts.definitions((f.display, f.statements) for f in rules.files)
    assert known["delta_leaf"].default == "4" and known["delta_leaf"].where == f"{mine}:11"


def test_a_program_part_other_than_base_is_refused(tmp_path: Path) -> None:
    """A check under ``#program NAME.`` was silently never grounded."""
    (tmp_path / "later.lp").write_text(
        "#program base.\nok.\n#program later.\n"
        'violation(never, 0, none, x) :- cand_task(harvest).\n'
        'violation_kind(never, sequence, error, "never grounded").\n', encoding="utf-8")
    with pytest.raises(RulesError) as info:
        RuleSet.load([tmp_path])
    assert info.value.location == f"{tmp_path / 'later.lp'}:3"
    assert "#program later. is refused: only the parts base/0 are grounded" in str(info.value)


def test_a_replacement_may_keep_the_parts_of_the_file_it_replaces(tmp_path: Path) -> None:
    from agrilogic.solver.ruleset import packaged_dir

    text = (packaged_dir() / "planner.lp").read_text(encoding="utf-8")
    assert "#program infeasible(p, a, i, t)." in text
    mine = tmp_path / "my_planner.lp"
    mine.write_text(text, encoding="utf-8")
    assert RuleSet.load(replace=[f"planner.lp={mine}"]).program("planner")
    added = tmp_path / "extra" / "more.lp"
    added.parent.mkdir()
    added.write_text("#program infeasible(p, a, i, t).\nblocked(p, a, i, t).\n", encoding="utf-8")
    with pytest.raises(RulesError, match=r"more\.lp:1: #program infeasible\(p, a, i, t\)\. is refused"):
        RuleSet.load([added.parent])
    wrong = tmp_path / "wrong.lp"
    wrong.write_text("#program other.\na.\n", encoding="utf-8")
    with pytest.raises(RulesError, match=r"wrong\.lp:1: #program other\. is refused: only the parts base/0, "
                                         r"infeasible/4 are grounded"):
        RuleSet.load(replace=[f"planner.lp={wrong}"])


def test_loading_runs_under_the_solve_timeout(tmp_path: Path) -> None:
    """Loading the rules used to be outside --solve-timeout."""
    from agrilogic.errors import SolveTimeout

    (tmp_path / "a.lp").write_text("a.\n", encoding="utf-8")
    with pytest.raises(SolveTimeout) as info:
        RuleSet.load([tmp_path], solve_timeout_s=1e-9)
    assert info.value.one_line().startswith("loading the rules (")
    assert "ran past the 1e-09 s bound (--solve-timeout)" in info.value.one_line()
