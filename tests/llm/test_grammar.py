"""The decoding modes: free (none), schema, facts (ids from the FACT set, tokens from the vocabulary)."""

from __future__ import annotations

import copy
import importlib.util
import json
from pathlib import Path
from typing import Any

import pytest

from agrilogic.ontology import Ontology
from agrilogic.planners.llm.gbnf import GrammarError
from agrilogic.planners.llm.grammar import (
    ID_POSITIONS,
    build_grammar,
    facts_schema,
    ontology_vocabulary,
)
from agrilogic.schemas import plan_schema

_spec = importlib.util.spec_from_file_location("gbnf_oracle", Path(__file__).with_name("test_gbnf.py"))
assert _spec is not None and _spec.loader is not None
oracle = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(oracle)

ONTO = Ontology.load()
VOCAB = ontology_vocabulary(ONTO)


def test_free_has_no_grammar() -> None:
    assert build_grammar("free", plan_schema(ONTO)) is None


def test_unknown_mode() -> None:
    with pytest.raises(GrammarError, match="unknown decoding mode 'json'"):
        build_grammar("json", plan_schema(ONTO))


def test_facts_mode_makes_unknown_ids_and_tokens_impossible(fig4_facts: Any,
                                                            fig4_plan: dict[str, Any]) -> None:
    grammar = build_grammar("facts", plan_schema(ONTO), fig4_facts.object_ids, VOCAB)
    assert grammar is not None
    text = grammar.text
    assert oracle.accepts(text, fig4_plan)
    idle = {"task": "idle", "target_id": None, "cooperation": False, "actions": []}
    assert oracle.accepts(text, idle)
    for mutate in (
        lambda p: p.__setitem__("target_id", 9),
        lambda p: p["actions"][0].__setitem__("object_id", 6),
        lambda p: p["evidence"]["attributes"][0].__setitem__(0, 42),
        lambda p: p["evidence"]["attributes"][0].__setitem__(1, "purple"),
        lambda p: p["evidence"]["relations"][0].__setitem__(1, "behind"),
        lambda p: p["evidence"]["relations"][0].__setitem__(2, 0),
    ):
        bad = copy.deepcopy(fig4_plan)
        mutate(bad)
        assert not oracle.accepts(text, bad), bad
    # The same hallucinations are expressible under the plain schema grammar.
    schema_text = build_grammar("schema", plan_schema(ONTO)).text  # type: ignore[union-attr]
    bad = copy.deepcopy(fig4_plan)
    bad["target_id"] = 9
    bad["evidence"]["attributes"][0][1] = "purple"
    assert oracle.accepts(schema_text, bad)


def test_facts_schema_is_a_copy_with_every_id_position_narrowed(fig4_facts: Any) -> None:
    original = plan_schema(ONTO)
    before = json.dumps(original, sort_keys=True)
    narrowed = facts_schema(original, fig4_facts.object_ids, VOCAB)
    assert json.dumps(original, sort_keys=True) == before
    ids = list(fig4_facts.object_ids)
    assert narrowed["properties"]["target_id"] == {"enum": ids + [None]}
    action = narrowed["properties"]["actions"]["items"]["properties"]
    assert action["object_id"] == {"enum": ids}
    assert len(ID_POSITIONS) == 5


def test_missing_position_is_an_error_not_a_skip(fig4_facts: Any) -> None:
    schema = plan_schema(ONTO)
    del schema["properties"]["evidence"]
    with pytest.raises(GrammarError, match="missing from the plan schema"):
        facts_schema(schema, fig4_facts.object_ids, VOCAB)


def test_wrong_type_at_an_id_position(fig4_facts: Any) -> None:
    schema = plan_schema(ONTO)
    schema["properties"]["target_id"] = {"type": "string"}
    with pytest.raises(GrammarError, match="must be an integer"):
        facts_schema(schema, fig4_facts.object_ids, VOCAB)


def test_empty_fact_set() -> None:
    with pytest.raises(GrammarError, match="no objects"):
        facts_schema(plan_schema(ONTO), [], VOCAB)
