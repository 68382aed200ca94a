"""agrilogic.errors: one root, one subclass per stage, each carrying what a person needs to fix the input."""

from __future__ import annotations

import pytest

from agrilogic.errors import (
    AgrilogicError,
    BackendError,
    InputError,
    OntologyError,
    PlanFormatError,
    RulesError,
    SceneError,
    SolveTimeout,
    UnknownTokenError,
)


@pytest.mark.parametrize("kind", [InputError, SceneError, PlanFormatError, UnknownTokenError, OntologyError,
                                  RulesError, BackendError, SolveTimeout])
def test_every_error_is_an_agrilogic_error_with_exit_2(kind: type[AgrilogicError]) -> None:
    assert issubclass(kind, AgrilogicError) and kind.exit_code == 2


def test_one_line_joins_whitespace() -> None:
    assert AgrilogicError("a\n  b\tc ").one_line() == "a b c"


def test_the_diagnostics_are_attributes() -> None:
    err = InputError("scene.json", "not JSON")
    assert (err.where, err.problem, str(err)) == ("scene.json", "not JSON", "scene.json: not JSON")
    tok = UnknownTokenError("objects[0].class", "fruits", "class", ("fruit", "leaf"))
    assert (tok.token, tok.kind, tok.vocabulary) == ("fruits", "class", ("fruit", "leaf"))
    assert str(tok) == "objects[0].class: unknown class 'fruits' (expected one of: fruit, leaf)"
    assert isinstance(tok, InputError)
    assert str(RulesError("bad", "asp/x.lp:3")) == "asp/x.lp:3: bad" and RulesError("bad").location is None
    t = SolveTimeout("grounding the verify program", 2.5)
    assert (t.what, t.timeout_s) == ("grounding the verify program", 2.5) and isinstance(t, RulesError)
    assert str(t).startswith("grounding the verify program ran past the 2.5 s bound (--solve-timeout)")
