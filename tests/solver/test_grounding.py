"""agrilogic.solver.grounding: a control ready to ground and solve; clingo's grounding errors carry
file:line; ``-c`` arguments; models and cores."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import clingo
import pytest

from agrilogic.errors import RulesError
from agrilogic.solver.grounding import const_args
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier

BROKEN = Path(__file__).resolve().parents[1] / "fixtures" / "broken"



def test_grounding_error_reports_file_and_line(two_leaves: Any, one_push: dict[str, Any]) -> None:
    with pytest.raises(RulesError) as info:
        Verifier(RuleSet.load([BROKEN / "unsafe.lp"])).check(two_leaves, one_push)
    assert info.value.location == f"{BROKEN / 'unsafe.lp'}:2"
    assert "unsafe" in str(info.value)


def test_const_args() -> None:
    assert const_args(["a=1", " b=x "]) == ["-c", "a=1", "-c", "b=x"]
    with pytest.raises(RulesError, match="bad constant"):
        const_args(["a=1.5"])


def test_models_and_core(rules: RuleSet) -> None:
    g = rules.control("domain", (), "{ p }. q :- p. #show q/0. #show p/0.", extra_args=["0"])  # every model
    g.ground([("base", [])])
    shown = {tuple(sorted(str(s) for s in atoms)) for atoms, _ in g.models()}
    assert shown == {(), ("p", "q")}
    assert g.core([(clingo.Function("p"), True)]) is None
    assert g.core([(clingo.Function("q"), True), (clingo.Function("p"), False)]) is not None
