"""Waiting for the canopy to come to rest before a re-observation (both kinds of arms)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from agrilogic.sim.outcome import ExecConfig

if TYPE_CHECKING:
    import mujoco  # the sim extra: imported where the simulation runs


def leaf_dofs(model: object) -> np.ndarray:
    """Velocity indices of every leaf's ball joint."""
    import mujoco  # optional extra (the sim extra): imported where the simulation runs

    m: mujoco.MjModel = model
    out: list[int] = []
    for j in range(m.njnt):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or ""
        if name.startswith("leafjoint"):
            out.extend(range(int(m.jnt_dofadr[j]), int(m.jnt_dofadr[j]) + 3))
    return np.asarray(out, dtype=int)


def wait_for_rest(step: Callable[[], None], data: object, dofs: np.ndarray,
                  cfg: ExecConfig) -> None:
    """Step until every leaf turns slower than ``rest_speed_rad_s`` for 0.1 s (or
    ``rest_timeout_s`` passes), so a re-observation does not catch a leaf mid-swing."""
    d: mujoco.MjData = data
    start, calm_since = float(d.time), float(d.time)
    while float(d.time) - start < cfg.rest_timeout_s:
        if dofs.size and float(np.max(np.abs(d.qvel[dofs]))) >= cfg.rest_speed_rad_s:
            calm_since = float(d.time)
        elif float(d.time) - calm_since >= 0.1:
            return
        step()
