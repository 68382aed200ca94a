"""Self-collision pairs and the derived list of disabled pairs (an SRDF-like table).

The derivation (run at load time, deterministic) disables a pair of robot shapes when

1. ``rigid``: both shapes hang on the same joint of the reduced model (the torso and
   head are locked, so every torso shape is on the universe joint): they never move
   relative to each other, so checking them is pointless;
2. ``adjacent``: their links are parent and child in the kinematic tree, skipping links
   without collision geometry (e.g. ``link_right_arm_4`` → ``link_right_arm_5``,
   ``link_torso_5`` → ``link_right_arm_0``); joint capsules overlap by construction;
3. ``neutral``: they overlap at the neutral pose (the locked torso posture with all arm
   joints at zero), like ``link_right_arm_3`` / ``link_right_arm_5`` on the RB-Y1.

Every other pair of shapes is checked.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import pinocchio as pin  # the motion extra: imported where a robot is loaded


@dataclass(frozen=True)
class DisabledPair:
    """A pair of robot collision shapes that is not checked, and why (see the module doc)."""

    first: str
    second: str
    reason: str

    def to_json(self) -> dict[str, str]:
        return {"first": self.first, "second": self.second, "reason": self.reason}


def _geometric_parent(full_model: pin.Model, link: str, geometric: set[str]) -> str | None:
    """The nearest ancestor link of ``link`` that carries collision geometry, or None."""
    frame_id = int(full_model.getFrameId(link))
    while frame_id != 0:
        frame_id = int(full_model.frames[frame_id].parentFrame)
        name = str(full_model.frames[frame_id].name)
        if name in geometric and name != link:
            return name
    return None


def derive_disabled_pairs(
    full_model: pin.Model, reduced_model: pin.Model, geom_model: pin.GeometryModel, q_neutral: np.ndarray
) -> tuple[DisabledPair, ...]:
    """Derive the disabled pairs of ``geom_model`` (the reduced model's robot shapes).

    Args:
        full_model: the unreduced Pinocchio model (for the kinematic tree).
        reduced_model: the arms-only model ``geom_model`` is attached to.
        geom_model: robot collision shapes; ``geometryObjects[i].name`` is ``link/k``.
        q_neutral: the reduced model's neutral configuration [rad].
    """
    import pinocchio as pin

    objects = list(geom_model.geometryObjects)
    links = [o.name.split("/")[0] for o in objects]
    geometric = set(links)
    parent = {link: _geometric_parent(full_model, link, geometric) for link in geometric}
    gm = geom_model.copy()
    gm.removeAllCollisionPairs()
    pairs = [(i, j) for i in range(len(objects)) for j in range(i + 1, len(objects))]
    for i, j in pairs:
        gm.addCollisionPair(pin.CollisionPair(i, j))
    gd = pin.GeometryData(gm)
    data = reduced_model.createData()
    pin.computeCollisions(reduced_model, data, gm, gd, q_neutral, False)
    out: list[DisabledPair] = []
    for k, (i, j) in enumerate(pairs):
        a, b = objects[i], objects[j]
        if a.parentJoint == b.parentJoint:
            reason = "rigid"
        elif parent[links[i]] == links[j] or parent[links[j]] == links[i]:
            reason = "adjacent"
        elif gd.collisionResults[k].isCollision():
            reason = "neutral"
        else:
            continue
        out.append(DisabledPair(a.name, b.name, reason))
    return tuple(out)
