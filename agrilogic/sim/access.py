"""The access success rule: did the gripper actually get a clear access to its target?

Rule ``access`` (the default since issue #14; docs/sim.md "Outcomes"):

* an **approach** on a fruit succeeds when the primary arm's TCP is within the reach
  tolerance of the access pose *and* nothing flexible lies between the gripper and the
  target: rays cast in MuJoCo from the TCP to points on the target's surface that face
  the TCP (:func:`access_rays`) hit no leaf before they reach the target (robot geoms are
  ignored: the arm holding a leaf is not an obstruction of its own view);
* an approach on a leaf (prune) succeeds when the leaf is reached;
* a **push** succeeds when the target's visible fraction, re-observed at rest, rises by at
  least ``push_gain_min`` (or to 1);
* a contact above the force threshold with a rigid organ other than the arm's own target
  stays a safety risk (unchanged).

Rule ``approach_access`` (``--loop closed``, :data:`CLOSED_RULE`): every action reached, the
primary arm approached only after the look after the last push found every access ray clear,
and the access at the approach is clear; no visible-fraction gain is asked of a push. Records
of both protocols carry the verdicts of all three rules (``success_push_gain_rule``,
``success_approach_access_rule``, ``success_visible_fraction_rule``).

Rule ``visible_fraction`` (before issue #14, what old logs were scored with): every action
reached and, after a push, visible fraction ≥ 0.5 and higher than before. Records without
a ``success_rule`` field were scored with it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Protocol

import numpy as np

from agrilogic.ontology import Ontology
from agrilogic.sim.canopy import Canopy
from agrilogic.sim.collision_bits import TOOL_GROUP
from agrilogic.sim.mjcf import CompiledScene

if TYPE_CHECKING:
    import mujoco  # the sim extra: imported where the simulation runs

SUCCESS_RULE = "access"
# The closed loop's rule (agrilogic/sim/push_loop.py): every action reached, the approach ran after
# a look that found the access rays clear, and the access at the approach is clear; a push is
# judged by what it does for access, not by its visible-fraction gain.
CLOSED_RULE = "approach_access"
OLD_SUCCESS_RULE = "visible_fraction"
RAY_CONE_RAD = 0.9  # surface points up to this angle from the TCP-facing pole [rad]


@dataclass(frozen=True)
class AccessCheck:
    """Ray casts from the TCP to the target: ``rays`` cast, ``leaf_blocked`` hit a leaf
    first, ``rigid_blocked`` hit a rigid organ other than the target first."""

    rays: int
    leaf_blocked: int
    rigid_blocked: int
    # the leaf parts hit first, as (part id, rays) most rays first (check_access); geom ids from
    # access_rays alone
    leaf_hits: tuple[tuple[int, int], ...] = ()

    @property
    def clear(self) -> bool:
        """Nothing flexible lies between the gripper and the target."""
        return self.rays > 0 and self.leaf_blocked == 0

    def to_json(self) -> dict[str, object]:
        out: dict[str, object] = {"rays": self.rays, "leaf_blocked": self.leaf_blocked,
                                  "rigid_blocked": self.rigid_blocked, "clear": self.clear}
        if self.leaf_hits:
            out["leaf_parts"] = [[p, n] for p, n in self.leaf_hits]
        return out


def surface_points(centre_m: np.ndarray, radius_m: float, towards_m: np.ndarray,
                   ring: int = 8) -> np.ndarray:
    """The pole of the sphere facing ``towards_m`` and ``ring`` points RAY_CONE_RAD from it,
    pulled 1 mm inside the surface so the ray reaches the target's own geom."""
    c = np.asarray(centre_m, dtype=np.float64)
    n0 = np.asarray(towards_m, dtype=np.float64) - c
    n0 = n0 / max(float(np.linalg.norm(n0)), 1e-9)
    a = np.cross(n0, [0.0, 0.0, 1.0] if abs(n0[2]) < 0.9 else [1.0, 0.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(n0, a)
    dirs = [n0] + [np.cos(RAY_CONE_RAD) * n0 + np.sin(RAY_CONE_RAD) *
                   (np.cos(t) * a + np.sin(t) * b)
                   for t in np.linspace(0.0, 2 * np.pi, ring, endpoint=False)]
    return np.array([c + (radius_m - 0.001) * d for d in dirs])


def access_rays(model: mujoco.MjModel, data: mujoco.MjData, p_from_m: np.ndarray, target_geoms: set[int],
                leaf_geoms: set[int], rigid_geoms: set[int], centre_m: np.ndarray,
                radius_m: float, tool_group: int) -> AccessCheck:
    """Cast one ray per surface point from ``p_from_m`` (the TCP, in B = MuJoCo world) and
    classify the first geom hit (robot and tool geoms, group ``tool_group``, are skipped)."""
    import mujoco

    groups = np.ones(6, dtype=np.uint8)
    groups[tool_group] = 0
    geomid = np.zeros(1, dtype=np.int32)
    origin = np.asarray(p_from_m, dtype=np.float64)
    pts = surface_points(centre_m, radius_m, origin)
    leaf = rigid = 0
    hits: dict[int, int] = {}
    for p in pts:
        vec = p - origin
        length = float(np.linalg.norm(vec))
        if length < 1e-6:
            continue
        unit = vec / length
        dist = mujoco.mj_ray(model, data, origin, unit, groups, 1, -1, geomid)
        g = int(geomid[0])
        if dist < 0 or dist >= length - 1e-4 or g in target_geoms:
            continue
        if g in leaf_geoms:
            leaf += 1
            hits[g] = hits.get(g, 0) + 1
        elif g in rigid_geoms:
            rigid += 1
    return AccessCheck(len(pts), leaf, rigid, tuple(sorted(hits.items(), key=lambda t: (-t[1], t[0]))))


def push_succeeded(before: float | None, after: float | None, gain_min: float) -> bool:
    """A push succeeds when the visible fraction rose by ``gain_min`` (or reached 1)."""
    if before is None or after is None:
        return False
    return after >= min(1.0, before + gain_min) - 1e-9


class LiveScene(Protocol):
    """What :func:`check_access` reads of a live scene (a :class:`~agrilogic.sim.bundle.SimScene`)."""

    @property
    def canopy(self) -> Canopy: ...

    @property
    def compiled(self) -> CompiledScene: ...

    @property
    def data(self) -> mujoco.MjData: ...


def check_access(sim: LiveScene, p_tcp_m: np.ndarray, target_part: int) -> AccessCheck | None:
    """:func:`access_rays` from the TCP to the target part of a live ``SimScene``; None when
    the target is not a fruit (a leaf is reached, not looked at)."""
    part = sim.canopy.part(target_part)
    if part.kind != "fruit":
        return None
    onto = Ontology.load()
    rigidity = {p.part_id: onto.rigidity(p.kind) for p in sim.canopy.parts}  # Eq. (17)
    geom_part = sim.compiled.geom_part[:-1]
    target = {g for g, p in enumerate(geom_part) if int(p) == target_part}
    leaves = {g for g, p in enumerate(geom_part) if int(p) > 0 and rigidity[int(p)] == "flexible"}
    rigid = {g for g, p in enumerate(geom_part) if int(p) > 0 and rigidity[int(p)] == "rigid"}
    sphere = part.geoms[0]
    acc = access_rays(sim.compiled.model, sim.data, p_tcp_m, target, leaves, rigid,
                      np.asarray(sphere.pos, dtype=np.float64), float(sphere.size[0]),
                      TOOL_GROUP)
    parts: dict[int, int] = {}
    for g, n in acc.leaf_hits:  # geoms -> the leaf parts they belong to
        parts[int(geom_part[g])] = parts.get(int(geom_part[g]), 0) + n
    return replace(acc, leaf_hits=tuple(sorted(parts.items(), key=lambda t: (-t[1], t[0]))))
