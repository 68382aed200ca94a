"""menu_mask.MenuMask: only the next token of some menu entry survives, every other logit is -inf."""

from __future__ import annotations

import numpy as np

from agrilogic.planners.llm.menu_mask import MenuMask

MENU = ((5, 6, 7), (5, 8), (9,))


def test_allowed_follows_every_entry_sharing_the_prefix() -> None:
    mask = MenuMask(MENU, n_prompt=2)
    assert mask.allowed([]) == [5, 9]
    assert mask.allowed([5]) == [6, 8]
    assert mask.allowed([5, 6]) == [7]
    assert mask.allowed([5, 6, 7]) == []  # the entry is complete
    assert mask.allowed([4]) == []


def test_call_masks_everything_but_the_allowed_tokens() -> None:
    mask = MenuMask(MENU, n_prompt=2)
    logits = np.arange(12, dtype=np.single)
    out = mask(np.array([100, 101, 5]), logits)  # prompt [100, 101], generated [5]
    assert np.isfinite(out).nonzero()[0].tolist() == [6, 8]
    assert out[6] == 6.0 and out[8] == 8.0
    assert logits[0] == 0.0  # the input is not modified


def test_off_the_menu_leaves_the_logits_alone() -> None:
    logits = np.ones(12, dtype=np.single)
    assert (MenuMask(MENU, n_prompt=0)(np.array([3]), logits) == logits).all()
