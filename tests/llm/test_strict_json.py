"""Strict, bounded JSON for model output: what Python's json accepts but a plan may not carry."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from agrilogic.planners.llm.strict_json import MAX_DEPTH, JsonRejected, depth, loads

BROKEN_LLM = Path(__file__).resolve().parents[1] / "fixtures" / "broken" / "llm"


@pytest.mark.parametrize(("name", "problem"), [
    ("nan_target.txt", "NaN is not a JSON number"),
    ("infinite_displacement.txt", "Infinity is not a JSON number"),
    ("overflow_float.txt", "the number 1e999 is out of range"),
    ("huge_id.txt", "a number has more than 4300 digits"),
    ("deep.txt", f"nested deeper than {MAX_DEPTH} levels"),
])
def test_broken_model_outputs_are_rejected_with_a_reason(name: str, problem: str) -> None:
    text = (BROKEN_LLM / name).read_text()
    try:  # Python's json takes them, or fails with something other than JSONDecodeError ...
        json.loads(text)
    except json.JSONDecodeError:
        pytest.fail("a plain JSON error: nothing for the strict reader to add")
    except (RecursionError, ValueError):
        assert name in ("deep.txt", "huge_id.txt")
    with pytest.raises(JsonRejected, match=problem):  # ... the strict reader does not
        loads(text)


def test_python_json_alone_fails_differently_on_deeper_nesting() -> None:
    text = "[" * 100_000 + "]" * 100_000
    with pytest.raises(RecursionError):
        json.loads(text)
    with pytest.raises(JsonRejected, match="nested deeper"):
        loads(text)


def test_depth_bound_is_exact() -> None:
    ok = "[" * MAX_DEPTH + "]" * MAX_DEPTH
    assert depth(loads(ok), MAX_DEPTH) == MAX_DEPTH
    with pytest.raises(JsonRejected):
        loads("[" + ok + "]")
    assert depth({"a": [1, {"b": []}]}, 10) == 4 and depth(5, 10) == 0


def test_plain_json_is_unchanged() -> None:
    text = (Path(__file__).resolve().parents[2] / "examples" / "fig4_leaf_occlusion.plan.json").read_text()
    assert loads(text) == json.loads(text)
    assert loads(b'{"a": 1.5, "b": -2}') == {"a": 1.5, "b": -2}
    with pytest.raises(json.JSONDecodeError):
        loads("{not json")
    with pytest.raises(JsonRejected, match="not UTF-8"):
        loads(b'{"a": "\xff"}')
