"""``-c NAME=VALUE`` is checked against the rules' #const statements: name, kind and range."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from types import SimpleNamespace

import pytest

from agrilogic.errors import RulesError
from agrilogic.solver.consts import INT_MAX, check, definitions
from agrilogic.solver.ruleset import RuleSet

PRUNE = Path(__file__).resolve().parents[2] / "examples" / "prune_foliage.json"


def test_every_packaged_const_is_found_with_its_kind_and_place(rules: RuleSet) -> None:
    defs = definitions((f.display, f.statements) for f in rules.files)
    assert defs["delta_leaf"].kind == "integer" and defs["delta_leaf"].default == "3"
    assert defs["delta_leaf"].where == "asp/agronomy.lp:11"
    assert {"max_actions", "cluster_min", "confidence_band", "w_task"} <= set(defs)


@pytest.mark.parametrize(("item", "problem"), [
    ("delta_lef=99", "no #const delta_lef in the rules"),
    ("delta_leaf=abc", "delta_leaf is an integer (default 3, asp/agronomy.lp:11); got 'abc'"),
    ("delta_leaf=4294967299", "must be a 32-bit integer"),
    (f"delta_leaf={INT_MAX + 1}", "must be a 32-bit integer"),
    ("delta_leaf=-2147483649", "must be a 32-bit integer"),
    ("delta_leaf", "expected NAME=VALUE"),
    ("delta_leaf=3.5", "is an integer"),
    ("delta_leaf=\"x\"", "is an integer"),
])
def test_bad_items_are_one_line_input_errors(rules: RuleSet, item: str, problem: str) -> None:
    with pytest.raises(RulesError) as err:
        RuleSet.load((), [item])
    message = err.value.one_line()
    assert problem in message and "\n" not in str(err.value)
    if "no #const" in problem or "NAME=VALUE" in problem:
        assert "known constants: cluster_min=3, confidence_band=500, delta_leaf=3" in message


def test_good_items_are_normalised(rules: RuleSet) -> None:
    assert RuleSet.load((), ["delta_leaf=4", " cluster_min=+5 ", f"max_actions={INT_MAX}"]).consts == (
        "delta_leaf=4", "cluster_min=5", f"max_actions={INT_MAX}")


def test_a_symbol_const_of_user_rules_takes_symbols_only(tmp_path: Path) -> None:
    user = tmp_path / "mode.lp"
    user.write_text("% a user constant with a symbol default\n#const arm_mode = careful.\n")
    assert RuleSet.load([user], ["arm_mode=fast"]).consts == ("arm_mode=fast",)
    with pytest.raises(RulesError, match=r"arm_mode is a lower-case symbol \(default careful"):
        RuleSet.load([user], ["arm_mode=3"])
    with pytest.raises(RulesError, match=r"known constants: arm_mode=careful, cluster_min=3"):
        RuleSet.load([user], ["arm_mod=x"])
    with pytest.raises(RulesError, match="known constants: \\)"):  # no rules, no constants
        check(["x=1"], {})


def test_the_override_takes_effect(cli: Callable[..., SimpleNamespace]) -> None:
    base = cli("plan", PRUNE, "--json")
    higher = cli("plan", PRUNE, "--json", "-c", "delta_leaf=99")
    assert base.json["plan"]["task"] == "prune" and higher.json["plan"]["task"] != "prune"


@pytest.mark.parametrize("item", ["delta_lef=99", "delta_leaf=abc", "delta_leaf=4294967299"])
def test_the_cli_refuses_bad_items_with_exit_2(cli: Callable[..., SimpleNamespace], item: str) -> None:
    res = cli("plan", PRUNE, "-c", item)
    assert res.rc == 2 and res.out == ""
    assert res.err.count("\n") == 1 and res.err.startswith(f"agrilogic: error: -c {item}: ")
    assert "delta_leaf=3" in res.err or "is an integer" in res.err or "32-bit" in res.err


def test_help_says_what_is_checked(cli: Callable[..., SimpleNamespace]) -> None:
    text = " ".join(cli("plan", "--help").out.split())
    assert "must be a #const of the rules" in text and "32-bit integer" in text


def _defs(text: str) -> list[object]:
    from clingo import ast

    out: list[object] = []
    ast.parse_string(text, out.append)
    return out


def test_a_user_redefinition_of_a_const_in_force_is_refused() -> None:
    """Issue #29: clingo keeps one of two #const definitions without a word."""
    from agrilogic.solver.consts import refuse_redefinitions

    packaged = ("asp/agronomy.lp", False, _defs("#const delta_leaf = 3.\n#const cluster_min = 3."))
    with pytest.raises(RulesError) as err:
        refuse_redefinitions([packaged, ("mine.lp", True, _defs("\n#const delta_leaf = 4."))])
    assert err.value.location == "mine.lp:2"
    assert "#const delta_leaf is already defined at asp/agronomy.lp:1 (= 3)" in str(err.value)
    assert "-c delta_leaf=VALUE" in str(err.value)
    # constants of its own, and a repeat inside one file, are the file's business
    refuse_redefinitions([packaged, ("mine.lp", True, _defs("#const my_cap = 1.\n#const my_cap = 1."))])
    # two packaged files are not a user's redefinition
    refuse_redefinitions([packaged, ("asp/other.lp", False, _defs("#const delta_leaf = 3."))])
