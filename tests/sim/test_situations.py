"""agrilogic.sim.situations: a draw with no room for the planted truss is an UnplantableDraw
(the next variant is drawn), not bad input."""

from __future__ import annotations

import pytest

from agrilogic.errors import AgrilogicError, InputError
from agrilogic.sim.canopy import UnplantableDraw, generate_canopy


def test_the_issue_draw_is_unplantable_and_names_itself_not_bad_densities() -> None:
    """Seed 1300029 (campaign seed 13, trial 29), dense_unripe_occluded, variant 5: the central
    plant's own two trusses fill the band the planted cluster is tried in at all 20 heights.
    It raised InputError("densities", ...) before, which aborted the campaign."""
    with pytest.raises(UnplantableDraw) as caught:
        generate_canopy(1300029, "dense_unripe_occluded", variant=5)
    err = caught.value
    assert isinstance(err, AgrilogicError) and not isinstance(err, InputError)
    assert err.where == "dense_unripe_occluded seed 1300029 variant 5"
    assert err.problem.startswith("no room on the central plant for the scenario's truss")
    assert str(err) == f"{err.where}: {err.problem}" and "\n" not in err.one_line()


def test_the_neighbouring_variants_of_that_seed_plant_their_cluster() -> None:
    for variant in (4, 6):
        canopy = generate_canopy(1300029, "dense_unripe_occluded", variant=variant)
        assert canopy.planted_target is not None and canopy.variant == variant
        assert canopy.parts[canopy.planted_target - 1].kind == "fruit"
