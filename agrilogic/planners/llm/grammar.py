"""Decoding constraints for the four modes: ``free``, ``schema``, ``facts``, ``choices``.

* ``free``   — no grammar (the paper: generate, then verify).
* ``schema`` — the GBNF of the decision JSON Schema (``agrilogic.schemas.plan_schema``).
* ``facts``  — the same schema with every object-id position restricted to the ids of this FACT
  set and every token position restricted to the ontology vocabulary, so an unsupported object
  reference cannot be generated at all.  (Whether a cited pair or triple *is* a FACT is still the
  verifier's call; the grammar only narrows the alphabet.)
* ``choices`` — the solver as the model's menu: clingo enumerates the best valid decisions of this
  scene (``AspPlanner.enumerate``, ranked by the planner's preferences) and the grammar admits
  exactly those JSON texts, so the model chooses among verified plans instead of writing one.

The positions are named by JSON pointer (``prefixItems`` also matches the older tuple form
``"items": [...]``) in :data:`ID_POSITIONS` / :data:`TOKEN_POSITIONS`; a
pointer that no longer resolves in the schema is a :class:`GrammarError`, never a silent skip.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Mapping, Sequence
from typing import Any, Literal

from agrilogic.planners.llm.gbnf import Grammar, GrammarError, literal, schema_to_gbnf
from agrilogic.planners.llm_options import DECODINGS

Decoding = Literal["free", "schema", "facts", "choices"]

#: Integer positions that hold a scene object id.
ID_POSITIONS: tuple[str, ...] = (
    "/properties/target_id",
    "/properties/actions/items/properties/object_id",
    "/properties/evidence/properties/attributes/items/prefixItems/0",
    "/properties/evidence/properties/relations/items/prefixItems/0",
    "/properties/evidence/properties/relations/items/prefixItems/2",
)
#: String positions that hold a vocabulary token, with the vocabulary kind.
TOKEN_POSITIONS: tuple[tuple[str, str], ...] = (
    ("/properties/evidence/properties/attributes/items/prefixItems/1", "attribute"),
    ("/properties/evidence/properties/relations/items/prefixItems/1", "relation"),
)


def _resolve(schema: dict[str, Any], pointer: str) -> tuple[Any, str | int]:
    """The parent container and key of ``pointer`` in ``schema``."""
    parts: list[str] = pointer.strip("/").split("/")
    node: Any = schema
    for part in parts[:-1]:
        if isinstance(node, list):
            node = node[int(part)] if 0 <= int(part) < len(node) else None
        elif part == "prefixItems" and part not in node and isinstance(node.get("items"), list):
            node = node["items"]  # the pre-2020-12 tuple form: "items": [...]
        else:
            node = node.get(part)
        if node is None:
            break
    last: str | int = int(parts[-1]) if isinstance(node, list) else parts[-1]
    if node is None or (isinstance(node, list) and not 0 <= int(last) < len(node)) or (
        isinstance(node, dict) and last not in node
    ):
        raise GrammarError(pointer, "expected position is missing from the plan schema")
    return node, last


def _restrict_ids(node: Mapping[str, Any], pointer: str, ids: Sequence[int]) -> dict[str, Any]:
    kinds = node.get("type")
    allowed = kinds if isinstance(kinds, list) else [kinds]
    if "integer" not in allowed:
        raise GrammarError(pointer, f"an object-id position must be an integer, got {kinds!r}")
    values: list[Any] = sorted(set(ids))
    if "null" in allowed:
        values.append(None)
    if not values:
        raise GrammarError(pointer, "the FACT set has no objects to refer to")
    return {"enum": values}


def _restrict_token(node: Mapping[str, Any], pointer: str, vocab: Sequence[str]) -> dict[str, Any]:
    if node.get("type") != "string" and "enum" not in node:
        raise GrammarError(pointer, f"a token position must be a string, got {node!r}")
    if not vocab:
        raise GrammarError(pointer, "empty vocabulary")
    return {"enum": list(vocab)}


def facts_schema(
    schema: Mapping[str, Any], object_ids: Sequence[int], vocabulary: Mapping[str, Sequence[str]]
) -> dict[str, Any]:
    """A copy of the plan schema with id and token positions narrowed (``facts`` mode).

    Args:
        schema: the decision JSON Schema.
        object_ids: the ids of this FACT set.
        vocabulary: ``{"attribute": tokens, "relation": tokens}``.

    Raises:
        GrammarError: a position is missing or has an unexpected type.
    """
    out = copy.deepcopy(dict(schema))
    # Positions are replaced, never mutated: a sub-schema shared between positions stays intact.
    for pointer in ID_POSITIONS:
        parent, key = _resolve(out, pointer)
        parent[key] = _restrict_ids(parent[key], pointer, object_ids)
    for pointer, kind in TOKEN_POSITIONS:
        parent, key = _resolve(out, pointer)
        parent[key] = _restrict_token(parent[key], pointer, vocabulary.get(kind, ()))
    return out


def choice_text(plan: Mapping[str, Any]) -> str:
    """The one JSON text of a menu plan (compact, key order as given): what the grammar admits."""
    return json.dumps(plan, separators=(",", ":"))


def choices_grammar(plans: Sequence[Mapping[str, Any]]) -> Grammar:
    """A grammar whose language is exactly the given plans' JSON texts (``choices`` mode)."""
    if not plans:
        raise GrammarError("", "the solver found no valid decision to offer (choices mode)")
    names = [f"choice{k}" for k in range(len(plans))]
    lines = ["root ::= " + " | ".join(names)]
    lines += [f"{name} ::= {literal(plan)}" for name, plan in zip(names, plans, strict=True)]
    return Grammar("\n".join(lines) + "\n")


def build_grammar(
    decoding: str,
    schema: Mapping[str, Any],
    object_ids: Sequence[int] = (),
    vocabulary: Mapping[str, Sequence[str]] | None = None,
    choices: Sequence[Mapping[str, Any]] = (),
) -> Grammar | None:
    """The grammar for a decoding mode, or None for ``free``.

    Raises:
        GrammarError: unknown mode, or a schema the converter cannot express.
    """
    if decoding == "free":
        return None
    if decoding == "schema":
        return schema_to_gbnf(schema)
    if decoding == "facts":
        return schema_to_gbnf(facts_schema(schema, object_ids, vocabulary or {}))
    if decoding == "choices":
        return choices_grammar(choices)
    raise GrammarError("", f"unknown decoding mode {decoding!r} (expected one of {DECODINGS})")


def ontology_vocabulary(ontology: Any) -> dict[str, tuple[str, ...]]:
    """``{"attribute": ..., "relation": ...}`` from an :class:`~agrilogic.ontology.Ontology`."""
    return {"attribute": tuple(ontology.attribute_tokens), "relation": tuple(ontology.relations)}
