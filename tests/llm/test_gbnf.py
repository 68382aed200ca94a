"""JSON Schema → GBNF: explicit errors, reported relaxations, and the language it accepts.

The language is checked with an oracle: the (non-recursive) grammar is expanded into a Python
regular expression, and texts that satisfy / violate the schema are matched against it.
"""

from __future__ import annotations

import json
import re
from typing import Any

import pytest

from agrilogic.planners.llm.gbnf import GrammarError, schema_to_gbnf
from agrilogic.schemas import plan_schema

_TOKEN = re.compile(r'\s*("(?:[^"\\]|\\.)*"|\[(?:[^\]\\]|\\.)*\]|[a-z0-9-]+|\{\d+(?:,\d+)?\}|[()|?*+])')


def to_regex(gbnf: str) -> re.Pattern[str]:
    """Expand a non-recursive GBNF grammar into one anchored regular expression."""
    rules = dict(line.split(" ::= ", 1) for line in gbnf.strip().splitlines())

    def expand(name: str, depth: int = 0) -> str:
        assert depth < 50, "recursive grammar"
        out, body = [], rules[name]
        pos = 0
        while pos < len(body):
            m = _TOKEN.match(body, pos)
            assert m, body[pos:]
            tok, pos = m.group(1), m.end()
            if tok.startswith('"'):
                out.append("(?:" + re.escape(json.loads(tok)) + ")")
            elif tok.startswith("[") or tok.startswith("{") or tok in "|?*+)":
                out.append(tok)
            elif tok == "(":
                out.append("(?:")
            else:
                out.append("(?:" + expand(tok, depth + 1) + ")")
        return "".join(out)

    return re.compile(expand("root"), re.S)


def accepts(grammar_text: str, value: Any, spaced: bool = False) -> bool:
    sep = (", ", ": ") if spaced else (",", ":")
    return to_regex(grammar_text).fullmatch(json.dumps(value, separators=sep)) is not None


PLAN = {"task": "harvest", "target_id": 1, "cooperation": True,
        "actions": [{"primitive": "push", "arm": "secondary", "object_id": 2, "displacement": 0.08},
                    {"primitive": "approach", "arm": "primary", "object_id": 1}],
        "evidence": {"attributes": [[1, "ripe"]], "relations": [[1, "occluded", 2]]}}


def test_plan_schema_language() -> None:
    grammar = schema_to_gbnf(plan_schema())
    text = grammar.text
    assert text.startswith("root ::= ")
    assert accepts(text, PLAN) and accepts(text, PLAN, spaced=True)
    idle = {"task": "idle", "target_id": None, "cooperation": False, "actions": []}
    assert accepts(text, idle)
    assert accepts(text, dict(PLAN, evidence={}))
    assert not accepts(text, dict(PLAN, task="dance"))
    assert not accepts(text, {k: v for k, v in PLAN.items() if k != "cooperation"})
    assert not accepts(text, dict(PLAN, extra=1))
    assert not accepts(text, dict(PLAN, target_id="1"))
    # Narrowing keywords the grammar cannot express are reported, not dropped silently.
    assert any(r.endswith("displacement: maximum") for r in grammar.relaxed)


def test_every_repetition_is_bounded() -> None:
    text = schema_to_gbnf(plan_schema()).text
    assert "*" not in text and "+" not in text
    assert "{0,15}" in text  # maxItems 16 on actions


@pytest.mark.parametrize(("schema", "pointer", "words"), [
    ({"type": "object", "properties": {"a": {"type": "string", "pattern": "x"}},
      "patternProperties": {}}, "/", "unsupported keyword 'patternProperties'"),
    ({"type": "array"}, "/", "array without 'items'"),
    ({"type": "object", "properties": {"a": {}}}, "/properties/a", "unconstrained"),
    ({"$ref": "#/$defs/x"}, "/", "does not resolve"),
    ({"$defs": {"n": {"type": "array", "items": {"$ref": "#/$defs/n"}}}, "$ref": "#/$defs/n"},
     "/$defs/n/items", "recursive"),
    ({"type": "object", "required": ["b"], "properties": {}}, "/", "without a schema"),
    ({"type": "date"}, "/", "unknown type"),
    ({"type": "string", "minLength": 3, "maxLength": 1}, "/", "maxLength 1 < minLength 3"),
    ({"type": "array", "items": {"type": "null"}, "minItems": 2, "maxItems": 1}, "/",
     "maxItems 1 < minItems 2"),
])
def test_conversion_errors_name_keyword_and_pointer(schema: dict[str, Any], pointer: str,
                                                    words: str) -> None:
    with pytest.raises(GrammarError) as err:
        schema_to_gbnf(schema)
    assert err.value.pointer == pointer and words in str(err.value)


def test_optional_properties_and_commas() -> None:
    schema = {"type": "object", "properties": {"a": {"type": "integer"}, "b": {"type": "boolean"},
                                               "c": {"enum": ["x", None]}}, "required": ["b"]}
    text = schema_to_gbnf(schema).text
    for value in ({"b": True}, {"a": 1, "b": False}, {"b": True, "c": None},
                  {"a": -3, "b": True, "c": "x"}):
        assert accepts(text, value), value
    assert not accepts(text, {})
    assert to_regex(text).fullmatch('{,"b":true}') is None


def test_strings_arrays_and_tuples() -> None:
    schema = {"type": "object", "required": ["s", "t", "l"], "properties": {
        "s": {"type": "string", "maxLength": 3},
        "t": {"type": "array", "items": [{"type": "integer"}, {"const": "k"}],
              "additionalItems": False},
        "l": {"type": "array", "items": {"type": "number", "minimum": 0},
              "minItems": 1, "maxItems": 2},
    }}
    text = schema_to_gbnf(schema).text
    assert accepts(text, {"s": 'a"', "t": [5, "k"], "l": [0.5]})
    assert accepts(text, {"s": "", "t": [5, "k"], "l": [1, 2]})
    assert not accepts(text, {"s": "abcd", "t": [5, "k"], "l": [1]})
    assert not accepts(text, {"s": "", "t": [5, "k"], "l": []})
    assert not accepts(text, {"s": "", "t": [5, "k"], "l": [1, 2, 3]})
    assert not accepts(text, {"s": "", "t": [5, "k"], "l": [-1]})  # minimum 0: no sign
