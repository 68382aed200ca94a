"""Collision checking with coal through Pinocchio: the robot against itself and the plant.

Rigid plant structures are reconstructed from their boxes and depths (Section 3.4.1):
a fruit is a sphere (radius = mean half box side at its depth), a stem or pedicel a
capsule along the box's long mid-line (radius = half the short side). Every rigid
shape is inflated by the safety margin. Leaves are flexible and pushable: they are not
obstacles, except that a push's transit to a pre-contact pose beside the leaf may ask to
go around the leaf it is about to push (:func:`leaf_obstacles`, ``Checker(blocking=...)``),
so the arm does not drag that leaf on its way in. Self-collision uses the robot's shapes
minus the derived disabled pairs (:mod:`motion.selfcollision`).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from motion.camera import FloatArray
from motion.robot import RobotModel
from motion.scene3d import SceneGeometry

SAFETY_MARGIN_M = 0.01  # default inflation of every rigid plant shape [m]
# Kept between a right-arm and a left-arm shape [m]: the simulator counts any contact between
# the two arms as a safety risk (agrilogic/sim/robot_servo.py), and its servos lag the
# gate's path by a few millimetres; without it a tilted approach grazed the holding or
# resting arm at 0 N in 2 of 100 RB-Y1 trials (issue #14).
ARM_ARM_MARGIN_M = 0.01


@dataclass(frozen=True)
class Obstacle:
    """A rigid plant structure as a collision shape in the base frame.

    Attributes:
        object_id, cls: the scene object it models.
        kind: ``sphere`` (fruit), ``capsule`` (stem, pedicel) or ``box`` (a leaf).
        segment_base: (2, 3) capsule axis end points [m]; for a sphere or box both are the
            centre.
        radius_m: radius including the safety margin [m] (a box: its half thickness).
        half_extents_m: a box's half sizes along the columns of ``R_base`` [m].
        R_base: a box's orientation in B (columns: its axes).
        flexible: a leaf: checked only by a checker that names it in ``blocking``.
    """

    object_id: int
    cls: str
    kind: str
    segment_base: FloatArray
    radius_m: float
    half_extents_m: tuple[float, float, float] | None = None
    R_base: FloatArray | None = None  # noqa: N815
    flexible: bool = False

    @property
    def label(self) -> str:
        return f"{self.cls} {self.object_id}"


@dataclass(frozen=True)
class Contact:
    """One colliding pair: a robot shape and either another robot shape or an obstacle."""

    robot_shape: str
    other: str
    object_id: int | None

    @property
    def is_self(self) -> bool:
        return self.object_id is None


def obstacles_from_scene(geometry: SceneGeometry, margin_m: float = SAFETY_MARGIN_M
                         ) -> tuple[Obstacle, ...]:
    """Rigid placed objects of the scene as obstacles, sorted by id (flexible ones skipped)."""
    out = []
    for o in sorted(geometry.objects, key=lambda o: o.object_id):
        if not o.rigid:
            continue
        if o.cls == "fruit":
            seg = np.array([o.p_base, o.p_base])
            out.append(Obstacle(o.object_id, o.cls, "sphere", seg, o.radius_m + margin_m))
        else:
            out.append(Obstacle(o.object_id, o.cls, "capsule", np.array(o.segment_base),
                                o.radius_m + margin_m))
    return tuple(out)


LEAF_HALF_THICKNESS_M = 0.01  # a leaf box's half thickness along the view axis [m]


def leaf_obstacles(geometry: SceneGeometry) -> tuple[Obstacle, ...]:
    """Every placed leaf as a flexible box: its box at its depth (half width along u, half
    height along w, :data:`LEAF_HALF_THICKNESS_M` along z^B, camera view-plane axes), no
    safety margin. Only checkers that name a leaf in ``blocking`` see it."""
    z = np.asarray(geometry.camera.z_base, dtype=np.float64)
    z = z / np.linalg.norm(z)
    up = np.array([0.0, 0.0, 1.0])
    w = up - (up @ z) * z
    if np.linalg.norm(w) < 1e-6:
        w = np.array([1.0, 0.0, 0.0]) - z[0] * z
    w = w / np.linalg.norm(w)
    R = np.column_stack([np.cross(w, z), w, z])  # noqa: N806
    out = []
    for o in sorted(geometry.objects, key=lambda o: o.object_id):
        if o.rigid or o.cls != "leaf":
            continue
        out.append(Obstacle(o.object_id, o.cls, "box", np.array([o.p_base, o.p_base]),
                            LEAF_HALF_THICKNESS_M,
                            (o.half_width_m, o.half_height_m, LEAF_HALF_THICKNESS_M), R, True))
    return tuple(out)


def arm_of_shape(name: str) -> str | None:
    """``right``/``left`` for a shape on that arm (``link_right_arm_3/0``), else None."""
    for side in ("right", "left"):
        if f"_{side}_arm_" in name or f"ee_{side}" in name:
            return side
    return None


class CollisionWorld:
    """The robot's shapes plus a scene's obstacles, with every pair to check.

    Build once per scene; take a :meth:`checker` per motion, which may allow contact
    between one arm and given objects (the approach target).
    """

    def __init__(self, robot: RobotModel, obstacles: Iterable[Obstacle] = ()) -> None:
        import coal
        import pinocchio as pin

        self.robot = robot
        self.obstacles = tuple(obstacles)
        gm = robot.geom_model.copy()
        n_robot = gm.ngeoms
        names = [o.name for o in gm.geometryObjects]
        self._pairs: list[tuple[str, str, int | None]] = [
            (names[p.first], names[p.second], None) for p in gm.collisionPairs]
        for ob in self.obstacles:
            a, b = np.asarray(ob.segment_base[0]), np.asarray(ob.segment_base[1])
            if ob.kind == "sphere":
                shape, placement = coal.Sphere(ob.radius_m), pin.SE3(np.eye(3), a)
            elif ob.kind == "box":
                hx, hy, hz = ob.half_extents_m or (ob.radius_m,) * 3
                rot_b = np.asarray(ob.R_base if ob.R_base is not None else np.eye(3))
                shape, placement = coal.Box(2 * hx, 2 * hy, 2 * hz), pin.SE3(rot_b, a)
            else:
                axis = b - a
                length = float(np.linalg.norm(axis))
                rot = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]),
                                                    axis / max(length, 1e-9)).matrix()
                shape, placement = coal.Capsule(ob.radius_m, length), pin.SE3(rot, 0.5 * (a + b))
            gid = gm.addGeometryObject(pin.GeometryObject(f"obj{ob.object_id}", 0, 0,
                                                          placement, shape))
            for i in range(n_robot):
                gm.addCollisionPair(pin.CollisionPair(i, gid))
                self._pairs.append((names[i], ob.label, ob.object_id))
        self.geom_model = gm
        self.flexible_ids = frozenset(ob.object_id for ob in self.obstacles if ob.flexible)

    def checker(self, allowed: Iterable[tuple[str, int]] = (),
                blocking: Iterable[int] = ()) -> Checker:
        """A validity checker; ``allowed`` lists (arm side, object id) contacts to ignore,
        ``blocking`` the flexible obstacles (leaves) to treat as obstacles this time."""
        return Checker(self, frozenset(allowed), frozenset(blocking))


class Checker:
    """Answers "is configuration q collision-free?" for one motion (holds coal state)."""

    def __init__(self, world: CollisionWorld, allowed: frozenset[tuple[str, int]],
                 blocking: frozenset[int] = frozenset()) -> None:
        import pinocchio as pin

        self._pin = pin
        self.world = world
        self.allowed = allowed
        self._model = world.robot.model
        self._data = self._model.createData()
        self._gdata = pin.GeometryData(world.geom_model)
        self._active = []
        for k, (shape, other, oid) in enumerate(world._pairs):
            sides = {arm_of_shape(shape), arm_of_shape(other)}
            if oid is None and sides == {"right", "left"}:
                self._gdata.collisionRequests[k].security_margin = ARM_ARM_MARGIN_M
            if oid is not None and ((arm_of_shape(shape), oid) in allowed or (
                    oid in world.flexible_ids and oid not in blocking)):
                self._gdata.deactivateCollisionPair(k)
            else:
                self._active.append(k)
        self.calls = 0

    def is_free(self, q: FloatArray) -> bool:
        """Whether the 14-DoF configuration q [rad] touches nothing it may not touch."""
        self.calls += 1
        return not self._pin.computeCollisions(
            self._model, self._data, self.world.geom_model, self._gdata, q, True)

    def contacts(self, q: FloatArray) -> tuple[Contact, ...]:
        """Every colliding pair at q, obstacle contacts first, in a stable order."""
        self._pin.computeCollisions(
            self._model, self._data, self.world.geom_model, self._gdata, q, False)
        results = self._gdata.collisionResults
        found = [Contact(*self.world._pairs[k]) for k in self._active
                 if results[k].isCollision()]
        return tuple(sorted(found, key=lambda c: (c.is_self, c.object_id or 0, c.robot_shape)))
