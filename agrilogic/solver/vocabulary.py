"""The ontology's vocabulary as ASP facts: ``vocab(Kind, Token).``, the verifier's word list.

The schema checks in ``asp/verify/`` test every token of a plan against these facts, so the
vocabulary is read from ``ontology/greenhouse.yaml`` and never restated in the rules.
"""

from __future__ import annotations

from functools import lru_cache

from clingo import ast

from agrilogic.facts import parse_program
from agrilogic.ontology import Ontology


@lru_cache(maxsize=4)
def vocabulary_program(onto: Ontology) -> tuple[ast.AST, ...]:
    """The vocabulary atoms, parsed once per ontology."""
    return parse_program(vocabulary_atoms(onto))


def vocabulary_atoms(onto: Ontology) -> str:
    """``vocab(Kind, Token).`` for every token of the ontology (the verifier's vocabulary)."""
    rows = [("class", t) for t in onto.classes]
    rows += [("attribute", t) for t in onto.attribute_tokens]
    rows += [("relation", t) for t in onto.relations]
    rows += [("task", t) for t in onto.tasks]
    rows += [("primitive", t) for t in onto.primitives]
    rows += [("arm", t) for t in onto.arms]
    return "".join(f"vocab({k},{t}).\n" for k, t in rows)
