"""JSON Schema → GBNF (llama.cpp grammar), converted here so that nothing is lost silently.

llama-cpp-python's own ``response_format`` conversion drops keywords it does not know and falls
back to "any JSON"; this one does the opposite.  Every keyword is either

* structural and turned into grammar (``type``, ``properties``, ``required``, ``items``,
  ``prefixItems`` or the tuple form ``items: [...]`` with ``additionalItems`` (exactly the
  prefix is generated), ``minItems``/``maxItems``, ``enum``, ``const``, ``oneOf``/``anyOf``,
  ``$ref``, ``minLength``/``maxLength``),
* an annotation with no effect on the text (``title``, ``description``, ``default`` ...),
* a *narrowing* constraint the grammar cannot express (``maximum``, ``if``/``then``, ``not`` ...):
  the grammar then admits a superset, and the keyword is listed in :attr:`Grammar.relaxed` so
  callers can see what is left to the verifier, or
* unknown — :class:`GrammarError`, naming the keyword and its JSON pointer.

Every repetition is bounded (arrays by ``maxItems`` or ``max_items``, strings by ``maxLength`` or
``max_string_chars``, numbers by digit counts), so a constrained generation always ends.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from agrilogic.errors import BackendError

ANNOTATIONS = frozenset({
    "title", "description", "$schema", "$id", "$comment", "default", "examples", "$defs",
    "definitions", "deprecated", "readOnly", "writeOnly", "additionalProperties",
    "unevaluatedProperties", "unevaluatedItems",
})
NARROWING = frozenset({
    "minimum", "maximum", "exclusiveMinimum", "exclusiveMaximum", "multipleOf", "pattern",
    "format", "uniqueItems", "if", "then", "else", "dependentRequired", "dependentSchemas",
    "not", "allOf", "contains", "minContains", "maxContains", "propertyNames",
    "minProperties", "maxProperties",
})
STRUCTURAL = frozenset({
    "type", "properties", "required", "items", "prefixItems", "minItems", "maxItems", "enum",
    "const", "oneOf", "anyOf", "$ref", "minLength", "maxLength", "additionalItems",
})

_STRING_CHAR = r'[^"\\\x7F\x00-\x1F] | "\\" (["\\/bfnrt] | "u" [0-9a-fA-F]{4})'


class GrammarError(BackendError):
    """A JSON Schema the converter cannot turn into a grammar; names the keyword and where it is."""

    def __init__(self, pointer: str, problem: str) -> None:
        self.pointer = pointer or "/"
        self.problem = problem
        super().__init__(f"grammar: schema {self.pointer}: {problem}")


@dataclass(frozen=True)
class Grammar:
    """A GBNF grammar and what it does not enforce.

    Attributes:
        text: the GBNF source; the start rule is ``root``.
        relaxed: ``"<pointer>: <keyword>"`` for each narrowing keyword left to the verifier.
    """

    text: str
    relaxed: tuple[str, ...] = ()


def literal(value: Any) -> str:
    """The GBNF literal matching the compact JSON text of ``value``."""
    return json.dumps(json.dumps(value, separators=(",", ":")))


class _Builder:
    def __init__(self, root: Mapping[str, Any], max_items: int, max_string_chars: int) -> None:
        self.root = root
        self.max_items = max_items
        self.max_string_chars = max_string_chars
        self.rules: dict[str, str] = {}
        self.by_body: dict[str, str] = {}
        self.relaxed: list[str] = []
        self.ref_stack: list[str] = []

    def rule(self, hint: str, body: str) -> str:
        """Add (or reuse) a rule with this body; returns its name."""
        if body in self.by_body:
            return self.by_body[body]
        base = "".join(c if c.isalnum() else "-" for c in hint).strip("-").lower() or "r"
        name, n = base, 1
        while name in self.rules or name in ("root", "ws", "char"):
            n += 1
            name = f"{base}-{n}"
        self.rules[name] = body
        self.by_body[body] = name
        return name

    def visit(self, schema: Any, ptr: str, hint: str) -> str:
        """The GBNF expression matching every compact JSON text of ``schema`` (a subset of it)."""
        if schema is True or schema == {}:
            raise GrammarError(ptr, "unconstrained value (true or {}) cannot be bounded")
        if not isinstance(schema, Mapping):
            raise GrammarError(ptr, f"expected a schema object, got {schema!r}")
        for key in schema:
            if key in NARROWING:
                self.relaxed.append(f"{ptr or '/'}: {key}")
            elif key not in ANNOTATIONS and key not in STRUCTURAL:
                raise GrammarError(ptr, f"unsupported keyword {key!r}")
        if "$ref" in schema:
            return self._ref(str(schema["$ref"]), ptr)
        if "const" in schema:
            return literal(schema["const"])
        if "enum" in schema:
            values = schema["enum"]
            if not isinstance(values, list) or not values:
                raise GrammarError(ptr, "enum must be a non-empty list")
            return "(" + " | ".join(literal(v) for v in values) + ")"
        for key in ("oneOf", "anyOf"):
            if key in schema:
                alts = [self.visit(s, f"{ptr}/{key}/{i}", hint) for i, s in enumerate(schema[key])]
                if not alts:
                    raise GrammarError(ptr, f"{key} must be a non-empty list")
                return self.rule(hint, " | ".join(alts))
        kinds = schema.get("type")
        if kinds is None:
            raise GrammarError(ptr, "no 'type', 'enum', 'const', 'oneOf', 'anyOf' or '$ref'")
        if isinstance(kinds, list):
            alts = [self._typed(dict(schema, type=k), ptr, hint) for k in kinds]
            return "(" + " | ".join(alts) + ")"
        return self._typed(schema, ptr, hint)

    def _ref(self, ref: str, ptr: str) -> str:
        if not ref.startswith("#/"):
            raise GrammarError(ptr, f"only local $ref are supported, got {ref!r}")
        if ref in self.ref_stack:
            raise GrammarError(ptr, f"recursive $ref {ref!r} cannot be bounded")
        node: Any = self.root
        for part in ref[2:].split("/"):
            if not isinstance(node, Mapping) or part not in node:
                raise GrammarError(ptr, f"$ref {ref!r} does not resolve")
            node = node[part]
        self.ref_stack.append(ref)
        try:
            return self.visit(node, ref[1:], ref.rsplit("/", 1)[-1])
        finally:
            self.ref_stack.pop()

    def _typed(self, schema: Mapping[str, Any], ptr: str, hint: str) -> str:
        kind = schema["type"]
        if kind == "null":
            return '"null"'
        if kind == "boolean":
            return '("true" | "false")'
        if kind in ("integer", "number"):
            return self._number(schema, kind == "integer")
        if kind == "string":
            lo = int(schema.get("minLength", 0))
            hi = int(schema.get("maxLength", self.max_string_chars))
            if hi < lo:  # never pass {m,n} with n < m on: llama.cpp's parser hangs on it
                raise GrammarError(ptr, f"maxLength {hi} < minLength {lo}")
            return self.rule(f"{hint}-string", f'"\\"" char{{{lo},{hi}}} "\\""')
        if kind == "array":
            return self._array(schema, ptr, hint)
        if kind == "object":
            return self._object(schema, ptr, hint)
        raise GrammarError(ptr, f"unknown type {kind!r}")

    def _number(self, schema: Mapping[str, Any], integer: bool) -> str:
        lo = schema.get("minimum", schema.get("exclusiveMinimum"))
        sign = "" if isinstance(lo, int | float) and lo >= 0 else '"-"? '
        whole = '("0" | [1-9] [0-9]{0,8})' if integer else '("0" | [1-9] [0-9]{0,5})'
        frac = "" if integer else ' ("." [0-9]{1,6})?'
        return self.rule("integer" if integer else "number", f"{sign}{whole}{frac}")

    def _array(self, schema: Mapping[str, Any], ptr: str, hint: str) -> str:
        prefix = schema.get("prefixItems")
        items = schema.get("items")
        if prefix is None and isinstance(items, list):
            prefix, items = items, False
        if prefix is not None:
            parts = [self.visit(s, f"{ptr}/prefixItems/{i}", hint) for i, s in enumerate(prefix)]
            body = ' "," ws '.join(parts)
            return self.rule(f"{hint}-tuple", f'"[" ws {body} ws "]"' if parts else '"[" "]"')
        if items is None or items is True:
            raise GrammarError(ptr, "array without 'items' cannot be bounded")
        lo = int(schema.get("minItems", 0))
        hi = int(schema.get("maxItems", self.max_items))
        if hi < lo:
            raise GrammarError(ptr, f"maxItems {hi} < minItems {lo}")
        if hi == 0:
            return '"[" ws "]"'
        item = self.visit(items, f"{ptr}/items", f"{hint}-item")
        more = f'("," ws {item}){{{max(lo - 1, 0)},{hi - 1}}}'
        inner = f"{item} {more}" if lo >= 1 else f"({item} {more})?"
        return self.rule(f"{hint}-list", f'"[" ws {inner} ws "]"')

    def _object(self, schema: Mapping[str, Any], ptr: str, hint: str) -> str:
        props = schema.get("properties", {})
        required = set(schema.get("required", ()))
        missing = required - set(props)
        if missing:
            raise GrammarError(ptr, f"required properties without a schema: {sorted(missing)}")
        members = [
            (f'{literal(name)} ws ":" ws '
             + self.visit(sub, f"{ptr}/properties/{name}", name), name in required)
            for name, sub in props.items()
        ]
        if not members:
            return '"{" ws "}"'
        # tail(i, first): members i.. in schema order; `first` = nothing written yet (no comma).
        tails: dict[tuple[int, bool], str] = {}

        def tail(i: int, first: bool) -> str:
            if i == len(members):
                return ""
            if (i, first) not in tails:
                kv, req = members[i]
                here = kv if first else f'"," ws {kv}'
                with_it = f"{here} {tail(i + 1, False)}".strip()
                if req:
                    body = with_it
                else:
                    without = tail(i + 1, first)
                    body = f"({with_it}) | ({without})" if without else f"({with_it})?"
                tails[(i, first)] = self.rule(f"{hint}-{i}", body)
            return tails[(i, first)]

        return self.rule(f"{hint}-object", f'"{{" ws {tail(0, True)} ws "}}"')


def schema_to_gbnf(
    schema: Mapping[str, Any], *, max_items: int = 8, max_string_chars: int = 64
) -> Grammar:
    """Convert a JSON Schema into a GBNF grammar of compact JSON texts that satisfy it.

    Args:
        schema: a JSON Schema (draft 2020-12 subset; see the module docstring).
        max_items: bound for arrays that have no ``maxItems``.
        max_string_chars: bound for strings that have no ``maxLength``.

    Returns:
        The grammar; its language is a subset of the schema's except for the keywords in
        :attr:`Grammar.relaxed`.

    Raises:
        GrammarError: on any keyword or construct that cannot be converted.
    """
    builder = _Builder(schema, max_items, max_string_chars)
    top = builder.visit(schema, "", "plan")
    lines = [f"root ::= {top}"]
    lines += [f"{name} ::= {body}" for name, body in builder.rules.items()]
    lines += ["ws ::= [ ]?", f"char ::= {_STRING_CHAR}"]
    return Grammar(text="\n".join(lines) + "\n", relaxed=tuple(builder.relaxed))
