"""The campaign's definition: the trial plan drawn from the mix, and the mix option's forms."""

from __future__ import annotations

from collections import Counter

import pytest

from agrilogic.errors import InputError
from agrilogic.eval.campaign.definition import mix_counts, plan_trials


def test_paper_mix_is_the_papers_distribution() -> None:
    specs = plan_trials(None, "paper", 0)
    assert len(specs) == 50
    counts = Counter(s.scenario for s in specs)
    harvest = counts["ripe_free"] + counts["ripe_leaf_occluded"] + counts["ripe_stem_occluded"]
    prune = counts["heavy_foliage"] + counts["heavy_foliage_occluded"]
    thin = counts["dense_unripe"] + counts["dense_unripe_occluded"]
    coop = counts["ripe_leaf_occluded"] + counts["heavy_foliage_occluded"] + counts["dense_unripe_occluded"]
    assert (harvest, prune, thin, coop) == (11, 14, 25, 14)
    assert [s.pair_id for s in specs[:2]] == ["t0000", "t0001"] and specs[3].seed == 3
    assert plan_trials(None, "paper", 0) == specs  # deterministic
    assert plan_trials(None, "paper", 1) != specs
    longer = plan_trials(120, "paper", 0)
    assert len(longer) == 120 and longer[:50] == specs and plan_trials(120, "paper", 0)[51].seed == 51


def test_mix_option_forms() -> None:
    assert mix_counts("paper") == "paper"
    assert mix_counts("ripe_free=2, dense_unripe:3") == {"ripe_free": 2, "dense_unripe": 3}
    for bad in ("ripe_free", "ripe_free=x", ""):
        with pytest.raises(InputError):
            mix_counts(bad)
    with pytest.raises(InputError, match="unknown scenario"):
        plan_trials(None, "nope=3", 0)
