"""Attributes of Section 3.2.4: a learned colour head, ripeness by Eq. (16), rigidity by Eq. (17).

Only the fruit colour (red / green / yellow) is learned, from the object's RoI feature and
its Motifs context. Ripeness is never predicted directly: the ontology maps the colour
(Eq. 16) when FACTs are built. Rigidity is never learned nor written into a scene: it follows
from the class (Eq. 17); :func:`planning_attributes` shows what g(.) will derive.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from agrilogic.ontology import Ontology


class ColourHead(nn.Module):
    """P(colour | v_i) over the ontology's colours, from [f_i; c_i]."""

    def __init__(self, in_dim: int, num_colours: int = 3, hidden: int = 256) -> None:
        super().__init__()
        self.net = nn.Sequential(nn.Linear(in_dim, hidden), nn.ReLU(), nn.Linear(hidden, num_colours))

    def forward(self, feats: torch.Tensor, ctx: torch.Tensor) -> torch.Tensor:
        out: torch.Tensor = self.net(torch.cat([feats, ctx], dim=1))
        return out


def colour_loss(logits: torch.Tensor, colours: torch.Tensor) -> torch.Tensor:
    """Cross-entropy on the objects that have a GT colour (colour index >= 0); 0 when none do."""
    has = colours >= 0
    if not bool(has.any()):
        return logits.sum() * 0.0
    return F.cross_entropy(logits[has], colours[has])


def planning_attributes(cls: str, colour: str | None, onto: Ontology | None = None) -> tuple[str, ...]:
    """The attribute tokens FACT construction derives: ripeness (Eq. 16, fruit only) and rigidity (Eq. 17)."""
    onto = onto or Ontology.load()
    out = []
    if colour is not None:
        rip = onto.ripeness(cls, colour)
        if rip is not None:
            out.append(rip)
    out.append(onto.rigidity(cls))
    return tuple(out)
