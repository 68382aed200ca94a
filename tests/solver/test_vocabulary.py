"""agrilogic.solver.vocabulary: every token of the ontology as one ``vocab(Kind, Token).`` fact."""

from __future__ import annotations

from agrilogic.ontology import Ontology
from agrilogic.solver.vocabulary import vocabulary_atoms, vocabulary_program


def test_every_token_once_and_parsed_once() -> None:
    onto = Ontology.load()
    text = vocabulary_atoms(onto)
    lines = text.splitlines()
    assert len(lines) == len(set(lines))
    for kind, tokens in (("class", onto.classes), ("relation", onto.relations), ("task", onto.tasks),
                         ("primitive", onto.primitives), ("arm", onto.arms),
                         ("attribute", onto.attribute_tokens)):
        for token in tokens:
            assert f"vocab({kind},{token})." in lines
    assert len(lines) == sum(len(t) for t in (onto.classes, onto.relations, onto.tasks, onto.primitives,
                                              onto.arms, onto.attribute_tokens))
    assert vocabulary_program(onto) is vocabulary_program(onto)
