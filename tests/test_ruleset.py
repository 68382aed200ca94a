"""agrilogic.ruleset: the programs built from the rule files, ``--rules`` overrides and additions,
``-c`` constants and a missing rules path. (What each check means: test_check_docs.py; parsing
errors: test_rule_parse.py; grounding: test_grounding.py.)"""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from agrilogic.errors import RulesError
from agrilogic.planners.rules import RulePlanner
from agrilogic.ruleset import RuleSet
from agrilogic.verify import Verifier

FIX = Path(__file__).resolve().parent / "fixtures"
BROKEN = FIX / "broken"
OVERRIDE = FIX / "rules" / "override" / "precondition.lp"
OVERRIDE_DIR = FIX / "rules" / "override_dir"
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
@pytest.mark.parametrize("source", [OVERRIDE, OVERRIDE_DIR], ids=["file", "directory"])
def test_override_replaces_the_packaged_file(two_leaves: Any, one_push: dict[str, Any], source: Path) -> None:
    rules = RuleSet.load([source])
    checks = rules.checks()
    assert "no_push_policy" in checks
    assert "coop_without_push" not in checks  # the packaged precondition.lp is gone
    assert "push_not_occluder" not in checks
    assert "missing_approach" in checks  # the other packaged files stay
    assert "unknown_target" in checks
    names = [f.name for f in rules.program("verify")]
    assert names.count("verify/precondition.lp") == 1
    (replaced,) = [f for f in rules.program("verify") if f.name == "verify/precondition.lp"]
    assert replaced.path.resolve() == (source if source.is_file() else source / "verify" / "precondition.lp").resolve()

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


def test_override_and_extra_together(two_leaves: Any) -> None:
    rules = RuleSet.load([OVERRIDE, EXTRA])
    codes = {x.code for x in Verifier(rules).check(two_leaves, TWO_PUSHES).violations}
    assert {"no_push_policy", "too_many_pushes"} <= codes


def test_override_of_baseline_by_name(tmp_path: Path, b: SimpleNamespace) -> None:
    (tmp_path / "baseline.lp").write_text(
        "% always idle (a user replacement of the baseline)\n"
        "alg_task(idle).\n"
        "default_push_mm(80).\npush_displacement(80).\n"
        "#show alg_task/1.\n#show default_push_mm/1.\n#show push_displacement/1.\n"
    )
    rules = RuleSet.load([tmp_path])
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
