"""agrilogic.violation: the one shape of a failed check, with its text bounded (issue 31, items 6 and 10)."""

from __future__ import annotations

import json

import pytest

from agrilogic.violation import MAX_TEXT_CHARS, Violation, excerpt


def test_short_text_is_kept_as_it_is() -> None:
    v = Violation("schema", "error", "unknown_token", "plan.task: 'harvestt' is not one of [...]", detail="x")
    assert v.message == "plan.task: 'harvestt' is not one of [...]" and v.detail == "x"
    assert excerpt("a" * MAX_TEXT_CHARS) == "a" * MAX_TEXT_CHARS


def test_a_message_quoting_a_huge_value_is_cut_and_says_so() -> None:
    token = "x" * 7_000_000  # what JSON Schema quotes whole: "'xxx...' is not one of [...]"
    v = Violation("schema", "error", "unknown_token", f"plan.evidence: {token!r} is not one of ['ripe']",
                  detail=token)
    assert len(v.message) < MAX_TEXT_CHARS + 60 and v.message.endswith("more characters)")
    assert v.message.startswith("plan.evidence: 'xxx")
    assert len(v.detail or "") < MAX_TEXT_CHARS + 60
    assert len(json.dumps(v.to_json())) < 3 * MAX_TEXT_CHARS


@pytest.mark.parametrize("levels", [500, 5000])
def test_a_detail_nested_deep_is_bounded_text_never_an_internal_error(levels: int) -> None:
    """A violation rebuilt from a hand-edited record may carry any JSON value as its detail."""
    deep: object = []
    for _ in range(levels):
        deep = [deep]
    v = Violation("precondition", "error", "c", "m", detail=deep)  # type: ignore[arg-type]
    assert isinstance(v.detail, str) and len(v.detail) <= MAX_TEXT_CHARS + 60
    json.dumps(v.to_json())


def test_category_and_severity_are_still_checked() -> None:
    with pytest.raises(ValueError, match="category"):
        Violation("nonsense", "error", "c", "m")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="severity"):
        Violation("schema", "fatal", "c", "m")  # type: ignore[arg-type]
