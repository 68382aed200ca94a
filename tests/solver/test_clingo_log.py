"""agrilogic.solver.clingo_log: clingo's messages become one RulesError naming the file as the user knows it."""

from __future__ import annotations

import clingo
import pytest

from agrilogic.errors import RulesError
from agrilogic.solver.clingo_log import ClingoLog


def test_first_error_with_the_display_name() -> None:
    log = ClingoLog({"/abs/asp/x.lp": "asp/x.lp"})
    log(clingo.MessageCode.RuntimeError, "/abs/asp/x.lp:3:1-4: info: atom does not occur\n  more")
    log(clingo.MessageCode.RuntimeError, "/abs/asp/x.lp:7:2-5: error: syntax error, unexpected .\n")
    log(clingo.MessageCode.RuntimeError, "/abs/asp/x.lp:9:1: error: second\n")
    assert log.errors == [("asp/x.lp:7", "syntax error, unexpected ."), ("asp/x.lp:9", "second")]
    with pytest.raises(RulesError) as info, log.guard("fallback"):
        raise RuntimeError("parsing failed")
    assert info.value.location == "asp/x.lp:7" and str(info.value) == "asp/x.lp:7: syntax error, unexpected ."


def test_messages_without_a_location_and_the_fallback() -> None:
    log = ClingoLog({})
    log(clingo.MessageCode.RuntimeError, "just a note")
    with pytest.raises(RulesError) as info:
        log.raise_first("clingo failed on the verify program")
    assert info.value.location is None and str(info.value) == "clingo failed on the verify program"
    log(clingo.MessageCode.RuntimeError, "*** error: out of memory")
    with pytest.raises(RulesError, match=r"^\*\*\* error: out of memory$"):
        log.raise_first("fallback")
