"""agrilogic why: which rule, planner exclusion or preference rules a decision out, checked on the
examples and, against a brute-force search, on random small scenes."""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import pytest
import solver_oracle as so  # registered by tests/conftest.py
from hypothesis import given
from hypothesis import strategies as st

from agrilogic.diagnose import Diagnoser
from agrilogic.errors import InputError
from agrilogic.facts import FactSet
from agrilogic.plan import Plan
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier
from agrilogic.why import WhyAnswer, why

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"
LOC = re.compile(r"^asp/[a-z_/]+\.lp:\d+$")


@pytest.fixture(scope="module")
def diag(rules: RuleSet) -> Diagnoser:
    return Diagnoser(rules)


def _facts(stem: str) -> FactSet:
    return so.facts_of(so.load_json(EX / f"{stem}.json"))


def _why(diag: Diagnoser, facts: FactSet, task: str, target: int | None) -> WhyAnswer:
    return why(diag, facts, task, target)


def _kinds(answer: WhyAnswer) -> list[str]:
    return [r["kind"] for r in answer.reasons]


def _assert_rule_reasons_point_at_their_rules(b: SimpleNamespace, answer: WhyAnswer) -> None:
    for r in answer.reasons:
        assert r["rules"], r
        for loc in r["rules"]:
            assert LOC.match(loc), loc
        line = b.read_rule_line(r["rules"][0])
        if r["kind"].startswith("rule:"):
            assert r["rules"][0].startswith("asp/verify/")
            assert line.lstrip().startswith(f"violation({r['code']},"), (r["rules"][0], line)
        elif r["kind"] == "planner":
            assert r["rules"][0].startswith("asp/planner.lp:")
            assert line.lstrip().startswith(f"excluded({r['code']}("), line
        elif r["kind"] == "preference":
            assert r["rules"][0].startswith("asp/planner.lp:")
            assert line.lstrip().startswith(f"preference({r['priority']},"), line


# ---------------------------------------------------------------------------
# The four kinds of answer on the examples
# ---------------------------------------------------------------------------
def test_valid_but_not_preferred_names_the_preference(diag: Diagnoser, b: SimpleNamespace) -> None:
    facts = _facts("harvest_rigid_stem")
    answer = _why(diag, facts, "harvest", 1)
    assert not answer.chosen
    assert _kinds(answer) == ["preference"]
    reason = answer.reasons[0]
    assert reason["priority"] == 40  # the rigid stem on the approach line is a verifier warning
    assert "no verifier warning" in reason["message"]
    assert "this decision costs 1, the chosen plan 0" in reason["message"]
    _assert_rule_reasons_point_at_their_rules(b, answer)
    assert answer.best_plan is not None and answer.best_plan.target_id == 1
    assert answer.planner_plan is not None and answer.planner_plan.target_id == 3
    assert answer.baseline_decision == {"task": "harvest", "target_id": 3}
    text = answer.to_text()
    assert "[preference] preference 40" in text and "rule at asp/planner.lp:" in text


def test_invalid_decision_names_the_violated_rule(diag: Diagnoser, b: SimpleNamespace) -> None:
    answer = _why(diag, _facts("harvest_rigid_stem"), "harvest", 2)  # 2 is a stem
    assert not answer.chosen and answer.best_plan is None
    assert _kinds(answer) == ["rule:precondition"]
    assert answer.reasons[0]["code"] == "target_wrong_class"
    assert "obj(2,fruit)" in answer.reasons[0]["message"]
    _assert_rule_reasons_point_at_their_rules(b, answer)
    assert "rule at asp/verify/precondition.lp:" in answer.to_text()


def test_unknown_target_names_the_fact_rule(diag: Diagnoser, b: SimpleNamespace) -> None:
    answer = _why(diag, _facts("harvest_rigid_stem"), "harvest", 99)
    assert "unknown_target" in {r.get("code") for r in answer.reasons}
    assert "rule:fact" in _kinds(answer)
    _assert_rule_reasons_point_at_their_rules(b, answer)


def test_unwarranted_task_names_the_planner_exclusion(diag: Diagnoser, b: SimpleNamespace) -> None:
    answer = _why(diag, _facts("harvest_rigid_stem"), "prune", 4)  # one leaf < delta_leaf
    assert not answer.chosen and answer.best_plan is None
    assert _kinds(answer) == ["planner"]
    assert answer.reasons[0]["code"] == "not_warranted"
    assert "not_warranted(prune)" in answer.reasons[0]["message"]
    _assert_rule_reasons_point_at_their_rules(b, answer)


def test_idle_while_something_is_warranted_names_the_exclusion(diag: Diagnoser, b: SimpleNamespace) -> None:
    answer = _why(diag, _facts("harvest_rigid_stem"), "idle", None)
    assert _kinds(answer) == ["planner"]
    assert answer.reasons[0]["code"] == "idle_while_warranted"
    assert "idle_while_warranted(harvest)" in answer.reasons[0]["message"]
    _assert_rule_reasons_point_at_their_rules(b, answer)


@pytest.mark.parametrize(("stem", "task", "target"), [
    ("harvest_rigid_stem", "harvest", 3), ("idle_nothing", "idle", None), ("prune_foliage", "prune", 2),
    ("thin_cluster", "thin", 3)])
def test_the_chosen_decision_says_so(diag: Diagnoser, stem: str, task: str, target: int | None) -> None:
    answer = _why(diag, _facts(stem), task, target)
    assert answer.chosen
    assert answer.reasons == ()
    assert answer.planner_plan is not None
    assert (answer.planner_plan.task, answer.planner_plan.target_id) == (task, target)
    assert answer.best_plan == answer.planner_plan
    assert "the asp planner chooses this decision." in answer.to_text()


def test_why_json_shape(diag: Diagnoser) -> None:
    out = _why(diag, _facts("harvest_rigid_stem"), "harvest", 1).to_json()
    assert set(out) == {"decision", "chosen_by_asp_planner", "reasons", "best_plan_with_decision",
                        "asp_planner_plan", "baseline_decision", "warrants", "feasibility", "asp_planner_failure"}
    assert out["warrants"] == [{"task": "harvest", "counted": "ripe fruits", "constant": None, "need": 1,
                                "have": 2, "met": True, "rule": out["warrants"][0]["rule"]}]
    assert out["feasibility"] is False and out["asp_planner_failure"] is None
    assert out["decision"] == {"task": "harvest", "target_id": 1}
    assert out["chosen_by_asp_planner"] is False


# ---------------------------------------------------------------------------
# The warrant conditions with this scene's counts, no 'None', and --feasibility
# ---------------------------------------------------------------------------
def _one_unripe(b: SimpleNamespace) -> FactSet:
    return so.facts_of(b.scene([b.fruit(1, "green"), b.fruit(2, "green"), b.obj(3, "stem")],
                               [b.rel(1, "near", 3)]))


def test_why_prints_the_warrant_condition_with_this_scenes_count(diag: Diagnoser, b: SimpleNamespace) -> None:
    answer = _why(diag, _one_unripe(b), "thin", 1)
    assert [(w.task, w.need, w.have, w.met) for w in answer.warrants] == [("thin", 3, 1, False)]
    text = answer.to_text()
    assert ("- [warrant] thin needs >= 3 unripe fruits linked through near in one cluster (cluster_min); "
            "this scene has 1: not warranted\n") in text
    rule = answer.warrants[0].rule
    assert rule.startswith("asp/agronomy.lp:") and b.read_rule_line(rule).lstrip().startswith("warrant(thin,")
    assert "not_warranted(thin)" in text


def test_the_warrant_numbers_come_from_the_rules_in_force(b: SimpleNamespace) -> None:
    """-c cluster_min=1 changes the number the rules need; no Python copy of the threshold answers."""
    low = Diagnoser(RuleSet.load(consts=["cluster_min=1"]))
    answer = why(low, _one_unripe(b), "thin", 1)
    assert [(w.need, w.have, w.met) for w in answer.warrants] == [(1, 1, True)]
    assert answer.chosen and "this scene has 1: warranted" in answer.to_text()
    leaves = so.facts_of(b.scene([b.leaf(1), b.leaf(2)]))
    prune = why(Diagnoser(RuleSet.load(consts=["delta_leaf=2"])), leaves, "prune", 1).warrants
    assert [(w.counted, w.constant, w.need, w.have) for w in prune] == [("leaves", "delta_leaf", 2, 2)]


def test_idle_checks_every_warrant_and_never_prints_none(diag: Diagnoser, b: SimpleNamespace) -> None:
    answer = _why(diag, _one_unripe(b), "idle", None)
    assert [w.task for w in answer.warrants] == ["harvest", "prune", "thin"]
    assert not any(w.met for w in answer.warrants) and answer.chosen
    text = answer.to_text()
    assert "None" not in text and "nan" not in text
    assert text.startswith("decision: task idle, target none\n"
                           "rule baseline (Algorithm 1) chooses: task idle, target none\n"
                           "asp planner chooses: task idle, target none\n")
    assert "harvest needs >= 1 ripe fruits; this scene has 0: not warranted" in text
    assert "prune needs >= 3 leaves (delta_leaf); this scene has 0: not warranted" in text


def test_with_the_motion_gate_an_infeasible_decision_says_so(diag: Diagnoser) -> None:
    facts = _facts("harvest_rigid_stem")
    from agrilogic.violation import Violation

    def gate(plan: Plan, scene: object) -> tuple[Violation, ...]:  # everything on fruit 3 is out of reach
        if plan.target_id != 3:
            return ()
        return (Violation("feasibility", "error", "ik_unreachable", "fruit 3 is out of reach", (3,), "motion/ik.py",
                          1),)

    answer = why(diag, facts, "harvest", 3, gate)
    assert answer.feasibility and not answer.chosen and answer.best_plan is None
    assert answer.planner_plan is not None and answer.planner_plan.target_id == 1  # re-planned around it
    assert [(r["kind"], r["code"]) for r in answer.reasons] == [("feasibility", "ik_unreachable")]
    assert "the best plan with this decision is infeasible: fruit 3 is out of reach" in answer.to_text()
    assert "asp planner chooses with the motion gate (--feasibility): task harvest, target 1" in answer.to_text()
    assert why(diag, facts, "harvest", 1, gate).chosen


def test_why_takes_feasibility_on_the_command_line(cli: Callable[..., SimpleNamespace]) -> None:
    pytest.importorskip("pinocchio")
    r = cli("why", EX / "reach_stem_blocked.json", "--task", "harvest", "--target", "1", "--feasibility",
            "--tool-tilts", "none")
    assert r.rc == 0, r.err
    assert "asp planner with the motion gate (--feasibility) has no plan: no feasible plan" in r.out
    assert "- [feasibility] the best plan with this decision is infeasible: step 1 (approach" in r.out
    assert "rule at motion/ik.py:solve_ik" in r.out
    assert "[feasibility]" not in cli("why", EX / "reach_stem_blocked.json", "--task", "harvest", "--target", "1").out


def test_why_unknown_task_is_an_input_error(diag: Diagnoser) -> None:
    with pytest.raises(InputError):
        _why(diag, _facts("harvest_rigid_stem"), "weed", 1)


def test_diagnoser_why_is_the_why_module(diag: Diagnoser) -> None:
    facts = _facts("harvest_rigid_stem")
    assert diag.why(facts, "harvest", 1) == _why(diag, facts, "harvest", 1)


# ---------------------------------------------------------------------------
# Random small scenes against the brute force
# ---------------------------------------------------------------------------
@so.SETTINGS
@given(st.data())
def test_why_agrees_with_the_bruteforce(
    diag: Diagnoser, verifier: Verifier, b: SimpleNamespace, data: st.DataObject
) -> None:
    facts = so.facts_of(data.draw(so.scenes(ripe=data.draw(st.integers(0, 2)))))
    w = so.World.of(facts)
    if data.draw(st.booleans()):  # a decision the planner may make (not its choice), or any decision
        space = so.planner_space(w)
        top = min(space, key=lambda p: so.planner_cost(w, p))
        others = sorted({(p["task"], p["target_id"]) for p in space} - {(top["task"], top["target_id"])}, key=str)
        task, target = data.draw(st.sampled_from(others or [(top["task"], top["target_id"])]))
    else:
        task = data.draw(st.sampled_from(so.TASKS))
        target = None if task == "idle" else data.draw(st.sampled_from((*w.ids, 9)))
    answer = _why(diag, facts, task, target)
    _assert_rule_reasons_point_at_their_rules(b, answer)
    kinds = _kinds(answer)
    makes = [d for d in so.decisions(w) if (d["task"], d["target_id"]) == (task, target)]
    space = so.planner_space(w)
    best = min(so.planner_cost(w, p) for p in space)
    if not makes:
        assert any(k.startswith("rule:") for k in kinds), kinds
        assert not answer.chosen and answer.best_plan is None
    elif not so.task_allowed(w, task):
        assert "planner" in kinds and not any(k.startswith("rule:") for k in kinds)
        codes = {r["code"] for r in answer.reasons}
        assert codes == ({"not_warranted"} if task != "idle" else {"idle_while_warranted"})
        assert not answer.chosen and answer.best_plan is None
    else:
        mine = min(so.planner_cost(w, p) for p in space if (p["task"], p["target_id"]) == (task, target))
        assert answer.best_plan is not None
        assert verifier.check(facts, answer.best_plan).valid
        assert (answer.best_plan.task, answer.best_plan.target_id) == (task, target)
        assert so.planner_cost(w, answer.best_plan.to_json()) == mine
        planner = answer.to_json()["asp_planner_plan"]
        assert planner is not None and so.planner_cost(w, planner) == best
        if (planner["task"], planner["target_id"]) == (task, target):
            assert answer.chosen and answer.reasons == ()
        else:
            assert not answer.chosen
            differing = [lvl for lvl, x, y in zip(so.LEVELS, mine, best, strict=True) if x != y]
            if differing:
                assert kinds == ["preference"]
                assert answer.reasons[0]["priority"] == differing[0]
