"""Access from the approach alone, on the canopy as drawn: the geometric input of the label's
cooperation condition.

The rule sheet (``asp/reference.lp``) calls a candidate cooperative when a leaf occludes it
*and* the approach alone would not give access. Whether it would is geometry, not a rule, so
it is computed here and written as the FACT ``sheet_access(I, Rays, LeafBlocked)``
(agrilogic/sim/labels.py); the rule stays in the ``.lp`` file.

The test is the success rule's own (:func:`agrilogic.sim.access.check_access`: rays from the
TCP to the target's TCP-facing surface, a leaf hit first blocks), cast from the approach pose
of Eq. (26) with the camera-facing orientation R_EE^B, whose tool axis is the optical axis z^B:
p_app^B = p_tar^B - Δ_app z^B, where p_tar^B = ^B T_C p̄^C (Eq. 25) is the object's ``center_3d``
in the base frame, the point the motion gate places the target at. It runs on the scene at
rest, before any arm moved. A tilted approach that the gate falls back to is not looked at.
Only fruits are tested: a leaf target (prune) is reached, not looked at.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from agrilogic.sim.access import AccessCheck, check_access
from agrilogic.sim.canopy import Canopy
from agrilogic.sim.ground_truth import graph_block, graph_records
from agrilogic.sim.mjcf import CompiledScene
from motion.primitives import DELTA_APP_M

if TYPE_CHECKING:
    import mujoco  # the sim extra: imported where the simulation runs


@dataclass(frozen=True)
class _Live:
    """What :func:`check_access` reads of a live scene (canopy, compiled model, MuJoCo data)."""

    canopy: Canopy
    compiled: CompiledScene
    data: mujoco.MjData


def approach_point_m(graph: Mapping[str, Any], object_id: int,
                     delta_app_m: float = DELTA_APP_M) -> np.ndarray:
    """The TCP position of the camera-facing approach to ``object_id`` (Eqs. 25 and 26) [m, B].

    Raises:
        KeyError: no object ``object_id`` in ``graph``.
    """
    obj = next((o for o in graph_records(graph, "objects") if int(o["id"]) == object_id), None)
    if obj is None:
        raise KeyError(object_id)
    t = np.asarray(graph_block(graph, "camera")["T_base_camera"], dtype=np.float64)
    p_tar = t[:3, :3] @ np.asarray(obj["center_3d"], dtype=np.float64) + t[:3, 3]  # Eq. (25)
    return p_tar - delta_app_m * t[:3, 2]  # Eq. (26): z^B, the optical axis in B


def approach_alone(canopy: Canopy, compiled: CompiledScene, data: mujoco.MjData, graph: Mapping[str, Any],
                   delta_app_m: float = DELTA_APP_M) -> dict[int, AccessCheck]:
    """The access-ray test from the approach pose, for every visible fruit of ``graph`` (keyed
    by its ground-truth id), on the current state of ``data`` (the canopy as drawn)."""
    live = _Live(canopy, compiled, data)
    out: dict[int, AccessCheck] = {}
    for o in graph_records(graph, "objects"):
        if o["class"] != "fruit" or o.get("center_3d") is None:
            continue
        check = check_access(live, approach_point_m(graph, int(o["id"]), delta_app_m),
                             int(o["sim_part"]))
        if check is not None:
            out[int(o["id"])] = check
    return out
