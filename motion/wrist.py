"""An arm's wrist and tool sizes, read off its collision shapes (the hold pose, issue #14).

The clearing push (motion/clearing.py) needs two lengths that differ by robot: how far
beside a leaf's edge the pushing tool must start so that it does not already overlap the
blade (the tool's radius at the TCP), and how far from the other arm's approach axis the
holding TCP must end so that the two wrists, which run parallel behind two camera-facing
TCPs, do not collide (the wrist radii). The embedded arm's tool capsule is 0.04 m and its
wrist 0.045 m; the RB-Y1's wrist capsule (``link_*_arm_5``, 0.075 m) reaches 0.045 m past
the TCP, so it is the tool there too.
"""

from __future__ import annotations

import numpy as np

from motion.robot import RobotModel

# The tool radius [m] assumed when no collision shape contains the TCP (the embedded
# gripper capsule); motion/clearing.py's GRIPPER_CLEARANCE_M is this plus 5 mm.
DEFAULT_TOOL_RADIUS_M = 0.04
_WRIST_JOINTS = (5, 6)  # *_arm_5 (wrist pitch) and *_arm_6 (roll), and what is fixed to them


def _radius(geometry: object) -> float:
    """A shape's radius [m]; a box counts with half its middle side."""
    if hasattr(geometry, "radius"):
        return float(geometry.radius)
    return float(sorted(geometry.halfSide)[1])  # type: ignore[attr-defined]


def wrist_radius_m(robot: RobotModel, side: str) -> float:
    """The largest radius [m] of ``side``'s collision shapes on the wrist joints (the wrist
    and the gripper); 0 when the arm has none."""
    model = robot.model
    joints = {model.getJointId(f"{side}_arm_{i}") for i in _WRIST_JOINTS}
    radii = [_radius(o.geometry) for o in robot.geom_model.geometryObjects
             if o.parentJoint in joints]
    return max(radii, default=0.0)


def tool_radius_m(robot: RobotModel, side: str) -> float:
    """The largest radius [m] of ``side``'s wrist shapes that contain the TCP (at the home
    pose: a capsule whose axis segment passes within its radius of the TCP, a sphere whose
    centre does), i.e. what meets a leaf first; :data:`DEFAULT_TOOL_RADIUS_M` when none
    does."""
    import pinocchio as pin

    model, geom = robot.model, robot.geom_model
    data, gdata = model.createData(), pin.GeometryData(geom)
    q = np.asarray(robot.q_home)
    pin.framesForwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, geom, gdata)
    tcp = np.asarray(data.oMf[robot.arm(side).tcp_frame].translation)
    joints = {model.getJointId(f"{side}_arm_{i}") for i in _WRIST_JOINTS}
    out = 0.0
    for k, obj in enumerate(geom.geometryObjects):
        g = obj.geometry
        if obj.parentJoint not in joints or not hasattr(g, "radius"):
            continue
        placement = gdata.oMg[k]
        half = float(getattr(g, "halfLength", 0.0))
        axis = np.asarray(placement.rotation)[:, 2] * half
        a, b = np.asarray(placement.translation) - axis, np.asarray(placement.translation) + axis
        ab = b - a
        t = float(np.clip((tcp - a) @ ab / max(float(ab @ ab), 1e-12), 0.0, 1.0))
        if float(np.linalg.norm(a + t * ab - tcp)) <= float(g.radius):
            out = max(out, float(g.radius))
    return out or DEFAULT_TOOL_RADIUS_M
