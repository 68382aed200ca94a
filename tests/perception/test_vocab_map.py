"""Free-text predicates and category names onto the ontology."""

from __future__ import annotations

import pytest

from agrilogic.errors import InputError
from perception.data.vocab_map import map_category, normalise_predicate


def test_predicate_normalisation_is_subject_centric():
    assert normalise_predicate("attached to") == ("attached_to", False)
    assert normalise_predicate("In-Front-Of") == ("in_front_of", False)
    assert normalise_predicate("occludes") == ("occluded", True)
    assert normalise_predicate("behind") == ("in_front_of", True)
    with pytest.raises(InputError, match="unknown predicate 'supports'"):
        normalise_predicate("supports")


def test_category_names():
    assert map_category("Tomato") == ("fruit", None)
    assert map_category("red fruit") == ("fruit", "red")
    assert map_category("b_green", extra={"b_green": ("fruit", "green")}) == ("fruit", "green")
    with pytest.raises(InputError, match="unknown category 'branch'"):
        map_category("branch")
