"""Cart placement: park the robot's cart so that the reference target lies in the workspace.

Issue #14 / Section 4.2 (the reference target under "immediate feasibility constraints"):
an operator does not re-grow a canopy whose target the arm cannot reach, they move the
cart. When the rule sheet's first candidate fails the motion gate at the default stop,
:func:`cart_offsets` proposes a small, documented set of cart stops, and the caller
(agrilogic/eval/trial/observe.py) re-observes and re-labels the scene at each (the same
motion gate confirms) and keeps the first stop where the first candidate passes; otherwise
it keeps the default stop when a later candidate passes there, and re-draws the canopy when
none does.

A cart stop is a shift of the row relative to the robot's base frame B: ``dy_m`` along the
row (the cart rolls along its pipe rail; at most :data:`LATERAL_MAX_M`) and ``dx_m`` along
x (negative: the row comes closer, i.e. the cart stops nearer to it; the rail fixes the
distance within :data:`DEPTH_MAX_M`); heights never change. The shift is applied to the canopy itself
(:func:`agrilogic.sim.canopy.place_canopy`: every organ, the leaves' hinges and the greenhouse film), so the
MJCF, the rendered images, the ground truth, the FACTs, the gate and the execution all see
the same placement; ``Canopy.placement_m`` and the scene's ``sim`` block record it.

The proposed stops (the cheap geometric pre-placement) move the first candidate target so
that its approach pose (Eq. 26: ``p_tar - Δ_app z^B``) lands on an arm's workspace centre
(motion/workspace.py), for the arm that would act, in this order:

* not cooperative: ``primary`` (the right arm's centre), then ``secondary`` (the left
  arm's centre; the gate's mirrored roles let the left arm approach), then ``midline``;
* cooperative (the secondary arm pushes a leaf that hangs to the target's left):
  ``midline`` (between the two centres), then ``primary``, then ``secondary``;

each clamped to the bounds above; then, as an operator rolls the cart along the rail, the
``rail`` stops: every :data:`RAIL_STEP_M` along the row within :data:`LATERAL_MAX_M`, at the
first anchor's distance, nearest to the default stop first (a rigid organ in front of the
target or an arm's reach can hide a stop the anchors miss: on the RB-Y1, seed 14 of
``ripe_stem_occluded`` passes only at dy = +0.30 m). A stop within :data:`MIN_STEP_M` of the
default or of an earlier one is skipped. Deterministic: no random draw.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from agrilogic.sim.bundle import SimScene
from agrilogic.sim.canopy import Canopy
from agrilogic.sim.ground_truth import graph_records
from agrilogic.sim.plants import Geom
from agrilogic.sim.rig import T_BASE_CAMERA
from motion.primitives import camera_facing_rotation
from motion.workspace import workspace_centre

if TYPE_CHECKING:
    from motion.feasibility import FeasibilityGate

LATERAL_MAX_M = 0.30  # |dy|: the cart stops anywhere along the rail, within the 3-plant section
DEPTH_MAX_M = 0.05  # |dx|: the rail fixes the distance to the row within a few centimetres
MIN_STEP_M = 0.03  # stops closer than this to an earlier one (or to the default) are skipped
RAIL_STEP_M = 0.10  # the rail stops' spacing along the row, after the anchors


@dataclass(frozen=True)
class CartOffset:
    """One cart stop: the row's shift in B [m] and the anchor it was aimed at."""

    anchor: str  # primary | secondary | midline | rail
    dx_m: float
    dy_m: float

    def to_json(self) -> dict[str, object]:
        return {"anchor": self.anchor, "dx_m": round(self.dx_m, 4), "dy_m": round(self.dy_m, 4)}


def _clamp(v: float, bound: float) -> float:
    return float(np.clip(v, -bound, bound))


def cart_offsets(p_target_b: np.ndarray, cooperative: bool, centres: dict[str, np.ndarray],
                 delta_app_m: float, z_base: tuple[float, float, float] | np.ndarray = (1.0, 0.0, 0.0),
                 primary_side: str = "right") -> tuple[CartOffset, ...]:
    """The cart stops to try, in order (module docstring).

    Args:
        p_target_b: the first candidate target's centre in B at the default stop [m].
        cooperative: the reference plan pushes a leaf with the secondary arm first.
        centres: ``{"right": ..., "left": ...}`` workspace centres of the TCP [m, B].
        delta_app_m: Δ_app of Eq. (26) [m]; ``z_base``: the approach axis z^B.
    """
    secondary_side = "left" if primary_side == "right" else "right"
    approach = np.asarray(p_target_b, dtype=np.float64) - delta_app_m * np.asarray(z_base, float)
    anchors = {"primary": np.asarray(centres[primary_side]),
               "secondary": np.asarray(centres[secondary_side]),
               "midline": (np.asarray(centres["right"]) + np.asarray(centres["left"])) / 2}
    order = ("midline", "primary", "secondary") if cooperative else \
        ("primary", "secondary", "midline")
    stops: list[tuple[str, np.ndarray]] = []
    for name in order:
        d = anchors[name] - approach
        stops.append((name, np.array([_clamp(float(d[0]), DEPTH_MAX_M),
                                      _clamp(float(d[1]), LATERAL_MAX_M)])))
    depth = float(stops[0][1][0])
    n = int(round(LATERAL_MAX_M / RAIL_STEP_M))
    stops += [("rail", np.array([depth, _clamp(k * RAIL_STEP_M, LATERAL_MAX_M)]))
              for k in sorted(range(-n, n + 1), key=lambda k: (abs(k), k))]
    out: list[CartOffset] = []
    seen = [np.zeros(2)]
    for name, xy in stops:
        if min(float(np.linalg.norm(xy - s)) for s in seen) < MIN_STEP_M:
            continue
        seen.append(xy)
        out.append(CartOffset(name, float(xy[0]), float(xy[1])))
    return tuple(out)


def _geom_centre(g: Geom) -> np.ndarray:
    return np.asarray(g.pos, dtype=np.float64)


def part_centre_b(canopy: Canopy, part_id: int) -> np.ndarray:
    """The true centre of a part in B [m] (a fruit: its sphere's centre)."""
    part = canopy.part(part_id)
    if part.kind == "fruit":
        return _geom_centre(part.geoms[0])
    return np.asarray(part.centroid_b, dtype=np.float64)


# ---------------------------------------------------------------------------------------------
# Parking the cart for a scene whose reference decision failed the gate
# ---------------------------------------------------------------------------------------------
_CENTRES: dict[tuple[str, str, float], dict[str, np.ndarray]] = {}


def arm_centres(gate: FeasibilityGate) -> dict[str, np.ndarray]:
    """Both arms' workspace centres for ``gate``'s robot and the sim camera's approach axis
    (motion/workspace.py; computed once per robot and process, about 10 s)."""
    key = (str(gate.robot.name), str(gate.robot.source), float(gate.config.roll_rad))
    if key not in _CENTRES:
        rot = camera_facing_rotation(T_BASE_CAMERA[:3, 2], roll_rad=gate.config.roll_rad)
        _CENTRES[key] = {s: np.asarray(workspace_centre(gate.robot, s, rot))
                         for s in ("right", "left")}
    return _CENTRES[key]


def _candidates(labels: Mapping[str, object]) -> list[int]:
    """The reference's ranked candidates: ``labels["candidates"]``, the ids agrilogic/sim/labels.py writes."""
    found = labels.get("candidates") or []
    if not isinstance(found, list):
        raise TypeError(f"the labels' candidates must be a list, got {type(found).__name__}")
    return [int(c) for c in found]


def offsets_for(scene: SimScene, gate: FeasibilityGate) -> tuple[CartOffset, ...]:
    """The cart stops for ``scene``'s first reference candidate (none without a candidate)."""
    ranked = _candidates(scene.labels)
    if not ranked:
        return ()
    part = {int(o["id"]): int(o["sim_part"]) for o in graph_records(scene.graph, "objects")}
    p = part_centre_b(scene.canopy, part[int(ranked[0])])
    coop = bool(scene.labels["cooperation"]) and scene.labels.get("target_id") == ranked[0]
    return cart_offsets(p, coop, arm_centres(gate), float(gate.config.delta_app_m),
                        T_BASE_CAMERA[:3, 2], str(gate.robot.config.primary_side))


@dataclass(frozen=True)
class StopOutcome:
    """One cart stop tried: the stop, whether its re-labelled scene was kept, and why not
    (``why``: what the caller's ``why`` said of the rejected scene; "" when kept)."""

    offset: CartOffset
    kept: bool
    why: str = ""

    def to_json(self) -> dict[str, object]:
        return {**self.offset.to_json(), "kept": self.kept, "why": self.why}


def park_cart(scene: SimScene, build: Callable[[tuple[float, float]], SimScene],
              accept: Callable[[SimScene], bool], gate: FeasibilityGate,
              why: Callable[[SimScene], str] | None = None
              ) -> tuple[SimScene | None, tuple[StopOutcome, ...]]:
    """Try :func:`offsets_for` in order: ``build(placement_m)`` re-observes and re-labels the
    same canopy from that cart stop (with the gate); the first scene ``accept`` takes is
    returned with its ``labels["placement"]``, else None. Also returns every stop tried, in
    order, with ``why(rejected scene)`` for each one not kept. ``scene`` itself is left open;
    rejected placed scenes are closed."""
    stops: list[StopOutcome] = []
    for off in offsets_for(scene, gate):
        placed = build((off.dx_m, off.dy_m))
        if accept(placed):
            placed.labels["placement"] = off.to_json()
            return placed, (*stops, StopOutcome(off, True))
        stops.append(StopOutcome(off, False, why(placed) if why is not None else "rejected"))
        placed.close()
    return None, tuple(stops)
