"""Tilted tool orientations: what the gate screens when the camera-facing R_EE^B fails.

Eq. (26) fixes the tool's orientation to R_EE^B, its axis along the optical axis z^B. On the
RB-Y1 that pose is often out of reach, or its wrist meets a neighbouring fruit or the arm
that holds a leaf (issue #14). The gate (motion/screening.py, motion/push.py) therefore
screens R_EE^B first, as the paper does, and then the tool axis turned by a few tilts
towards the four sides (:func:`tilted_orientations`); the first feasible one is kept and
reported. A tilted approach must not look at its target through more leaves than the
camera-facing one does (:func:`leaves_crossed`, a cheap geometric estimate), so a tilt
never turns a clear approach into one through the foliage.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from motion.camera import FloatArray, frozen_array
from motion.clearing import view_plane_axes
from motion.scene3d import ObjectGeometry, SceneGeometry

# Tool-axis tilts [deg] screened after the camera-facing orientation fails (MotionGateConfig).
TOOL_TILTS_DEG = (15.0, 30.0)

#: Where a tilted approach comes from, and the TCP-frame axis its tool axis turns about:
#: turning z^B about +y_EE tilts it towards +x_EE (the base's up), so the TCP then comes
#: from below the target.
TILT_SIDES = (("below", (0.0, 1.0, 0.0)), ("above", (0.0, -1.0, 0.0)),
              ("right", (1.0, 0.0, 0.0)), ("left", (-1.0, 0.0, 0.0)))


def tilted_orientations(R_ee_base: FloatArray, tilts_deg: tuple[float, ...]  # noqa: N803
                        ) -> tuple[tuple[str, FloatArray], ...]:
    """Approach orientations to screen, the camera-facing R_EE^B first (Eq. 26 as written).

    Each non-zero tilt θ gives four orientations whose tool axis is z^B turned by θ towards
    the base's up, down and the two sides (rotations about the TCP's own x/y axes, so the
    tool keeps its roll); named ``camera`` and e.g. ``tilt15_below`` (the TCP comes from
    below the target). A tilt of 0 is the camera-facing orientation itself.
    """
    R = np.asarray(R_ee_base, dtype=np.float64)  # noqa: N806
    out: list[tuple[str, FloatArray]] = [("camera", frozen_array(R))]
    for tilt in tilts_deg:
        if tilt == 0.0:
            continue
        th = np.deg2rad(tilt)
        for side, axis in TILT_SIDES:
            k = np.asarray(axis)
            K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])  # noqa: N806
            rot = np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * (K @ K)
            out.append((f"tilt{tilt:g}_{side}", frozen_array(R @ rot)))
    return tuple(out)


def orientation_named(R_ee_base: FloatArray, name: str) -> FloatArray:  # noqa: N803
    """The orientation :func:`tilted_orientations` names ``name`` (``camera``, ``tilt30_left`` ...).

    Raises:
        ValueError: ``name`` is no such orientation.
    """
    if name == "camera":
        return frozen_array(np.asarray(R_ee_base, dtype=np.float64))
    head, _, side = name.partition("_")
    try:
        tilt = float(head.removeprefix("tilt")) if head.startswith("tilt") else float("nan")
    except ValueError:
        tilt = float("nan")
    if not np.isfinite(tilt) or side not in dict(TILT_SIDES):
        raise ValueError(f"no tool orientation named {name!r}: expected camera or tilt<deg>_"
                         f"{'|'.join(s for s, _ in TILT_SIDES)}")
    return dict(tilted_orientations(R_ee_base, (tilt,)))[f"tilt{tilt:g}_{side}"]


def leaves_crossed(geometry: SceneGeometry, p_from: FloatArray, p_to: FloatArray,
                   skip: Iterable[int] = (), radius_m: float = 0.0) -> int:
    """How many leaves lie between ``p_from`` and ``p_to`` [m, B]: a leaf is its box (half
    width and height, camera view-plane axes) in the plane ⊥ z^B at its centre, and a
    segment crosses it where it meets that plane inside the box. With ``radius_m`` > 0
    (the target's half width) the segments to ``p_to`` ± ``radius_m`` along the two
    view-plane axes count too, a leaf once if any of the five crosses it, so a leaf over
    the target's rim counts as the access rays of agrilogic/sim/access.py would see it.
    Leaves in ``skip`` (pushed aside earlier in the plan) are not counted."""
    z = np.asarray(geometry.camera.z_base, dtype=np.float64)
    z = z / np.linalg.norm(z)
    u, w = view_plane_axes(z)
    a = np.asarray(p_from, dtype=np.float64)
    centre = np.asarray(p_to, dtype=np.float64)
    ends = [centre] + ([centre + s * radius_m * axis for axis in (u, w) for s in (1.0, -1.0)]
                       if radius_m > 0.0 else [])
    skipped = set(skip)
    return sum(1 for o in geometry.objects
               if not (o.rigid or o.cls != "leaf" or o.object_id in skipped)
               and any(_crosses(o, a, b, z, u, w) for b in ends))


def _crosses(o: ObjectGeometry, a: FloatArray, b: FloatArray, z: FloatArray, u: FloatArray,
             w: FloatArray) -> bool:
    da, db = float((a - o.p_base) @ z), float((b - o.p_base) @ z)
    if da * db > 0.0 or da == db:
        return False  # both ends on one side of the leaf's plane
    rel = a + (b - a) * (da / (da - db)) - o.p_base
    return abs(float(rel @ u)) <= o.half_width_m and abs(float(rel @ w)) <= o.half_height_m
