"""The ontology YAML (paper Table 2) and the deterministic mappings of Eqs. (16)-(17)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from agrilogic.errors import OntologyError, UnknownTokenError
from agrilogic.ontology import Ontology


@pytest.fixture(scope="module")
def onto() -> Ontology:
    return Ontology.load()


def test_vocabularies_match_the_issue(onto: Ontology) -> None:
    assert set(onto.classes) == {"fruit", "leaf", "stem", "pedicel"}
    kinds = dict(onto.attribute_kinds)
    assert set(kinds["ripeness"]) == {"ripe", "unripe"}
    assert set(kinds["rigidity"]) == {"rigid", "flexible"}
    assert set(kinds["colour"]) == {"red", "green", "yellow"}
    assert set(onto.relations) == {"occluded", "attached_to", "near", "in_front_of"}
    assert set(onto.tasks) == {"harvest", "prune", "thin", "idle"}
    assert set(onto.primitives) == {"approach", "push"}
    assert set(onto.arms) == {"primary", "secondary"}


@pytest.mark.parametrize(
    ("cls", "colour", "expected"),
    [
        ("fruit", "red", "ripe"),
        ("fruit", "green", "unripe"),
        ("fruit", "yellow", "unripe"),
        # Eq. (16) applies to fruit only.
        ("leaf", "red", None),
        ("leaf", "green", None),
        ("stem", "green", None),
        ("pedicel", "yellow", None),
    ],
)
def test_ripeness_from_colour_eq16(onto: Ontology, cls: str, colour: str, expected: str | None) -> None:
    assert onto.ripeness(cls, colour) == expected


@pytest.mark.parametrize(
    ("cls", "expected"),
    [("leaf", "flexible"), ("stem", "rigid"), ("pedicel", "rigid"), ("fruit", "rigid")],
)
def test_rigidity_from_class_eq17(onto: Ontology, cls: str, expected: str) -> None:
    assert onto.rigidity(cls) == expected


def test_rigidity_is_not_an_input_kind(onto: Ontology) -> None:
    assert "rigid" not in onto.input_attribute_tokens
    assert "flexible" not in onto.input_attribute_tokens
    assert {"red", "green", "yellow", "ripe", "unripe"} <= set(onto.input_attribute_tokens)


def test_kind_of(onto: Ontology) -> None:
    assert onto.kind_of("red") == "colour"
    assert onto.kind_of("ripe") == "ripeness"
    assert onto.kind_of("flexible") == "rigidity"
    assert onto.kind_of("shiny") is None


@pytest.mark.parametrize("kind", ["class", "relation", "task", "primitive", "arm", "attribute"])
def test_require_names_token_and_place(onto: Ontology, kind: str) -> None:
    good = onto.vocabulary(kind)[0]
    assert onto.require(kind, good, "here") == good
    with pytest.raises(UnknownTokenError) as info:
        onto.require(kind, "banana", "scene.json: objects[3].class")
    msg = str(info.value)
    assert "'banana'" in msg
    assert "scene.json: objects[3].class" in msg
    assert good in msg  # the vocabulary is listed
    assert info.value.token == "banana"
    assert info.value.kind == kind


def test_require_rejects_non_string(onto: Ontology) -> None:
    with pytest.raises(UnknownTokenError):
        onto.require("class", 3, "x")


def test_yaml_mappings_are_the_ones_applied(onto: Ontology) -> None:
    raw = yaml.safe_load((Path(__file__).resolve().parents[1] / "ontology" / "greenhouse.yaml").read_text())
    assert dict(onto.ripeness_map) == raw["ripeness_from_colour"]["map"]
    assert dict(onto.rigidity_map) == raw["rigidity_from_class"]
    assert tuple(onto.ripeness_classes) == tuple(raw["ripeness_from_colour"]["applies_to"])


def _write(tmp_path: Path, text: str) -> str:
    p = tmp_path / "onto.yaml"
    p.write_text(text, encoding="utf-8")
    return str(p)


GOOD = (Path(__file__).resolve().parents[1] / "ontology" / "greenhouse.yaml").read_text()


@pytest.mark.parametrize(
    "text",
    [
        "- just\n- a list\n",
        "classes: [fruit]\n",  # missing sections
        GOOD.replace("classes: [fruit, leaf, stem, pedicel]", "classes: []"),
        GOOD.replace("leaf: flexible,", "leaf: bendy,"),  # unknown rigidity token
        GOOD.replace(", pedicel: rigid", ""),  # a class without rigidity
        GOOD.replace("red: ripe", "purple: ripe"),  # unknown colour
        "classes: [unterminated\n",
    ],
)
def test_malformed_ontology_is_an_ontology_error(tmp_path: Path, text: str) -> None:
    with pytest.raises(OntologyError):
        Ontology.load(_write(tmp_path, text))


def test_missing_ontology_file(tmp_path: Path) -> None:
    with pytest.raises(OntologyError):
        Ontology.load(str(tmp_path / "nope.yaml"))


def test_custom_ontology_loads(tmp_path: Path) -> None:
    onto = Ontology.load(_write(tmp_path, GOOD))
    assert onto == Ontology.load()
