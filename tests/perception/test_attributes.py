"""Attributes: the colour head's loss skips objects without a colour; Eqs. (16)-(17) via the ontology."""

from __future__ import annotations

import pytest

torch = pytest.importorskip("torch")

from perception.model.attributes import ColourHead, colour_loss, planning_attributes  # noqa: E402


def test_planning_attributes_follow_the_ontology():
    assert planning_attributes("fruit", "red") == ("ripe", "rigid")
    assert planning_attributes("fruit", "yellow") == ("unripe", "rigid")
    assert planning_attributes("leaf", None) == ("flexible",)
    assert planning_attributes("leaf", "green") == ("flexible",)  # colour gives ripeness to fruit only


def test_colour_loss_and_head():
    head = ColourHead(6, 3)
    logits = head(torch.randn(3, 4), torch.randn(3, 2))
    assert logits.shape == (3, 3)
    none = colour_loss(logits, torch.tensor([-1, -1, -1]))
    assert float(none.detach()) == 0.0 and none.requires_grad
    some = colour_loss(logits, torch.tensor([0, -1, 2]))
    expected = torch.nn.functional.cross_entropy(logits[[0, 2]], torch.tensor([0, 2]))
    assert float(some.detach()) == pytest.approx(float(expected.detach()))
