"""Mapping other tools' names onto the ontology: categories -> (class, colour), free-text predicates.

Annotation tools write categories and predicates as people type them ("attached to",
"Tomato", "occludes"). :func:`normalise_predicate` turns a predicate into an ontology token
and says whether subject and object must be swapped to make it subject-centric
(``<a occludes b>`` is ``<b occluded a>``; ``<a behind b>`` is ``<b in_front_of a>``).
"""

from __future__ import annotations

import re
from collections.abc import Mapping

from agrilogic.errors import InputError
from agrilogic.ontology import Ontology

# Free-text predicate -> (ontology token, swap subject and object).
PREDICATE_ALIASES: Mapping[str, tuple[str, bool]] = {
    "occluded": ("occluded", False), "occluded_by": ("occluded", False), "is_occluded_by": ("occluded", False),
    "hidden_by": ("occluded", False),
    "occludes": ("occluded", True), "occluding": ("occluded", True), "covers": ("occluded", True),
    "attached_to": ("attached_to", False), "attached": ("attached_to", False),
    "connected_to": ("attached_to", False), "grows_on": ("attached_to", False), "part_of": ("attached_to", False),
    "near": ("near", False), "next_to": ("near", False), "close_to": ("near", False), "beside": ("near", False),
    "adjacent_to": ("near", False), "nearby": ("near", False),
    "in_front_of": ("in_front_of", False), "front_of": ("in_front_of", False), "before": ("in_front_of", False),
    "behind": ("in_front_of", True),
}

# Category name -> (class, colour or None). Lower-cased, spaces and dashes as underscores.
CATEGORY_ALIASES: Mapping[str, tuple[str, str | None]] = {
    "fruit": ("fruit", None), "tomato": ("fruit", None), "tomatoes": ("fruit", None),
    "red_fruit": ("fruit", "red"), "ripe_fruit": ("fruit", "red"), "green_fruit": ("fruit", "green"),
    "unripe_fruit": ("fruit", "green"), "yellow_fruit": ("fruit", "yellow"),
    "leaf": ("leaf", None), "leaves": ("leaf", None), "leaflet": ("leaf", None),
    "stem": ("stem", None), "stalk": ("stem", None), "main_stem": ("stem", None),
    "pedicel": ("pedicel", None), "peduncle": ("pedicel", None), "petiole": ("pedicel", None),
}


def _key(text: str) -> str:
    return re.sub(r"[\s\-]+", "_", text.strip().lower())


def normalise_predicate(text: str, where: str = "predicate",
                        extra: Mapping[str, tuple[str, bool]] | None = None) -> tuple[str, bool]:
    """A free-text predicate as (ontology token, swap subject/object).

    Raises:
        InputError: the text maps to no ontology predicate (the message lists them).
    """
    key = _key(text)
    table = {**PREDICATE_ALIASES, **{_key(k): v for k, v in (extra or {}).items()}}
    if key in table:
        return table[key]
    vocab = Ontology.load().relations
    raise InputError(where, f"unknown predicate {text!r} (expected one of: {', '.join(vocab)}, "
                            "or a synonym such as 'attached to', 'occludes', 'behind')")


def map_category(name: str, where: str = "category",
                 extra: Mapping[str, tuple[str, str | None]] | None = None) -> tuple[str, str | None]:
    """A category name as (ontology class, colour or None).

    Raises:
        InputError: the name maps to no ontology class.
    """
    key = _key(name)
    table = {**CATEGORY_ALIASES, **{_key(k): v for k, v in (extra or {}).items()}}
    if key in table:
        return table[key]
    vocab = Ontology.load().classes
    raise InputError(where, f"unknown category {name!r} (expected one of: {', '.join(vocab)}, "
                            "or pass a category map)")
