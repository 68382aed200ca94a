"""Plant organs as values, and the seeded builder that grows a row of them.

All positions are in the robot base frame (metres, see :mod:`agrilogic.sim.canopy`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TypeAlias

import numpy as np

from agrilogic.errors import InputError
from agrilogic.sim.rig import CAMERA_POS_B as CAMERA_POS_B  # re-exported for the canopy modules

ROW_X_M = 0.70  # stem line, metres in front of the base origin
# The canopy's working zone is CANOPY_Z0_M above the cart top (z = 0, the robot's base):
# trusses at 1.0-1.3 m, in front of the arms and centred in the head camera's view.
CANOPY_Z0_M = 0.72
FLOOR_Z_M = -0.30  # the cart (a pipe-rail trolley) is 0.3 m high
TOP_Z_M = 1.3 + CANOPY_Z0_M

Rgba: TypeAlias = tuple[float, float, float, float]  # colour and alpha, each in [0, 1]

FRUIT_RGBA: dict[str, Rgba] = {
    "red": (0.78, 0.08, 0.06, 1.0),
    "yellow": (0.90, 0.72, 0.16, 1.0),
    "green": (0.38, 0.62, 0.22, 1.0),
}
LEAF_RGBA: Rgba = (0.17, 0.42, 0.13, 1.0)
STEM_RGBA: Rgba = (0.36, 0.50, 0.22, 1.0)
PEDICEL_RGBA: Rgba = (0.30, 0.52, 0.20, 1.0)


@dataclass(frozen=True)
class Geom:
    """One primitive: ``kind`` is capsule|sphere|ellipsoid; MuJoCo ``size`` semantics."""

    kind: str
    pos: tuple[float, float, float]
    size: tuple[float, float, float]
    quat: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    rgba: Rgba = (0.5, 0.5, 0.5, 1.0)


@dataclass(frozen=True)
class Leaf:
    """Compliance of a leaf: ball joint at ``anchor`` with spring [N m/rad] and damper."""

    anchor: tuple[float, float, float]
    stiffness_nm_per_rad: float
    damping_nms_per_rad: float


@dataclass(frozen=True)
class Part:
    """One scene-graph node: a stem, pedicel, fruit or leaf, with its parent in the plant tree."""

    part_id: int
    kind: str
    parent_id: int | None
    plant: int
    geoms: tuple[Geom, ...]
    colour: str = ""
    leaf: Leaf | None = None

    @property
    def centroid_b(self) -> np.ndarray:
        """Mean of the geom centres [m, base frame]."""
        centroid: np.ndarray = np.mean([g.pos for g in self.geoms], axis=0)
        return centroid


@dataclass(frozen=True)
class Densities:
    """How much of each organ a row section carries (ranges are inclusive)."""

    plants: int = 3
    plant_spacing_m: float = 0.34
    trusses_per_plant: tuple[int, int] = (1, 2)
    fruits_per_truss: tuple[int, int] = (2, 4)
    leaves_per_plant: tuple[int, int] = (1, 3)
    ripe_fraction: float = 0.0
    yellow_fraction: float = 0.25
    fruit_radius_m: tuple[float, float] = (0.018, 0.030)
    leaf_stiffness_nm_per_rad: float = 0.04
    leaf_damping_nms_per_rad: float = 0.002

    def check(self) -> None:
        """Raise InputError naming the first impossible density."""
        def bad(what: str) -> InputError:
            return InputError("densities", what)

        if not 1 <= self.plants <= 6:
            raise bad(f"plants must be 1..6, got {self.plants}")
        if not 0.15 <= self.plant_spacing_m <= 1.0:
            raise bad(f"plant_spacing_m must be 0.15..1.0, got {self.plant_spacing_m}")
        for name in ("trusses_per_plant", "fruits_per_truss", "leaves_per_plant"):
            lo, hi = getattr(self, name)
            if lo < 0 or hi < lo or hi > 8:
                raise bad(f"{name} must be 0 <= min <= max <= 8, got {(lo, hi)}")
        for name in ("ripe_fraction", "yellow_fraction"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise bad(f"{name} must be in [0, 1], got {v}")
        r_lo, r_hi = self.fruit_radius_m
        if not 0.005 <= r_lo <= r_hi <= 0.06:
            raise bad("fruit_radius_m must satisfy 0.005 <= min <= max <= 0.06, "
                      f"got {(r_lo, r_hi)}")
        if self.leaf_stiffness_nm_per_rad <= 0 or self.leaf_damping_nms_per_rad < 0:
            raise bad("leaf stiffness must be > 0 and damping >= 0")


def _unit(v: np.ndarray) -> np.ndarray:
    unit: np.ndarray = v / np.linalg.norm(v)
    return unit


def quat_from_axes(x: np.ndarray, y: np.ndarray,
                    z: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of the rotation whose columns are x, y, z."""
    r = np.column_stack([x, y, z])
    w = np.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    if w > 1e-6:
        q = [w, (r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w),
             (r[1, 0] - r[0, 1]) / (4 * w)]
    else:  # 180-degree rotations; pick the largest diagonal
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = np.sqrt(max(1e-12, 1.0 + r[i, i] - r[j, j] - r[k, k])) * 2
        q = [0.0, 0.0, 0.0, 0.0]
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i], q[1 + j], q[1 + k] = s / 4, (r[j, i] + r[i, j]) / s, (r[k, i] + r[i, k]) / s
    qw, qx, qy, qz = (float(v) for v in np.asarray(q) / np.linalg.norm(q))
    return (qw, qx, qy, qz)


def capsule(a: np.ndarray, b: np.ndarray, radius: float, rgba: Rgba) -> Geom:
    """A capsule between the points a and b (its local z axis along b - a)."""
    axis = _unit(b - a)
    ref = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = _unit(np.cross(ref, axis))
    y = np.cross(axis, x)
    half = float(np.linalg.norm(b - a) / 2)
    return Geom("capsule", tuple((a + b) / 2), (radius, half, 0.0), quat_from_axes(x, y, axis),
                rgba)


class PlantBuilder:
    """Grows stems, trusses (pedicels + fruits) and leaves; then plants a situation."""

    def __init__(self, rng: np.random.Generator, dens: Densities) -> None:
        self.rng = rng
        self.dens = dens
        self._parts: list[Part] = []
        self._stems: list[tuple[np.ndarray, np.ndarray, float]] = []

    # ---------------------------------------------------------------- helpers
    def _add(self, kind: str, parent: int | None, plant: int, geoms: list[Geom],
             colour: str = "", leaf: Leaf | None = None) -> int:
        pid = len(self._parts) + 1
        self._parts.append(Part(pid, kind, parent, plant, tuple(geoms), colour, leaf))
        return pid

    def parts(self) -> tuple[Part, ...]:
        return tuple(self._parts)

    def part(self, pid: int) -> Part:
        return self._parts[pid - 1]

    def stem_point(self, plant: int, z: float) -> np.ndarray:
        a, b, _ = self._stems[plant]
        t = (z - a[2]) / (b[2] - a[2])
        point: np.ndarray = a + t * (b - a)
        return point

    def _jitter(self, rgba: Rgba, amount: float = 0.06) -> Rgba:
        c = np.clip(np.asarray(rgba[:3]) + self.rng.uniform(-amount, amount, 3), 0, 1)
        r, g, b = (float(v) for v in c)
        return (r, g, b, 1.0)

    def _fruit_colour(self) -> str:
        if self.rng.uniform() < self.dens.ripe_fraction:
            return "red"
        return "yellow" if self.rng.uniform() < self.dens.yellow_fraction else "green"

    def _clear_of_parts(self, c: np.ndarray, r: float) -> bool:
        for p in self._parts:
            if p.kind in ("fruit", "stem"):
                for g in p.geoms:
                    if p.kind == "fruit" and np.linalg.norm(np.asarray(g.pos) - c) < g.size[0] + r:
                        return False
        for plant in range(len(self._stems)):
            s = self.stem_point(plant, float(c[2]))
            if np.linalg.norm((s - c)[:2]) < r + self._stems[plant][2] + 0.004:
                return False
        return True

    # ---------------------------------------------------------------- organs
    def add_fruit(self, plant: int, stem_id: int, node: np.ndarray, centre: np.ndarray,
                  radius: float, colour: str) -> int:
        """A pedicel from the truss node to the fruit top, then the fruit (Eq. (17): rigid)."""
        top = centre + np.array([0.0, 0.0, radius * 0.9])
        ped = self._add("pedicel", stem_id, plant,
                        [capsule(node, top, 0.0025, self._jitter(PEDICEL_RGBA, 0.03))])
        rgba = self._jitter(FRUIT_RGBA[colour], 0.05)
        return self._add("fruit", ped, plant, [Geom("sphere", tuple(centre), (radius, 0, 0),
                                                     rgba=rgba)], colour)

    def add_truss(self, plant: int, z: float, n: int, gap_m: tuple[float, float],
                  colours: list[str] | None = None) -> list[int]:
        """A truss at height z: n fruits hanging in front of the stem, spaced by gap_m."""
        rng, dens = self.rng, self.dens
        stem_id = plant + 1
        phi = rng.uniform(-0.9, 0.9)
        direc = np.array([-np.cos(phi), np.sin(phi), 0.0])
        node = self.stem_point(plant, z) + 0.012 * direc
        centre0 = node + 0.05 * direc + np.array([0.0, 0.0, -0.07])
        side = np.array([-direc[1], direc[0], 0.0])
        ids: list[int] = []
        placed: list[tuple[np.ndarray, float]] = []
        for k in range(n):
            r = rng.uniform(*dens.fruit_radius_m)
            for _ in range(60):
                off = rng.uniform(-1, 1) * side * 0.07 + rng.uniform(-0.5, 0.5) * direc * 0.05
                c = centre0 + off + np.array([0.0, 0.0, rng.uniform(-0.05, 0.02)])
                if not placed:
                    c = centre0.copy()
                ok = all(np.linalg.norm(c - pc) >= r + pr + gap_m[0] for pc, pr in placed)
                near = not placed or min(
                    np.linalg.norm(c - pc) - r - pr for pc, pr in placed) <= gap_m[1]
                if ok and near and self._clear_of_parts(c, r):
                    colour = colours[k] if colours else self._fruit_colour()
                    ids.append(self.add_fruit(plant, stem_id, node, c, r, colour))
                    placed.append((c, r))
                    break
        return ids

    def add_leaf(self, plant: int, anchor: np.ndarray, direc: np.ndarray, length_m: float,
                 n_leaflets: int, leaflet_m: tuple[float, float]) -> int:
        """A compound leaf: rachis + leaflets facing the aisle, hinged at ``anchor``."""
        rng, dens = self.rng, self.dens
        direc = _unit(direc)
        normal = np.array([-1.0, 0.0, 0.0]) + rng.uniform(-0.25, 0.25, 3)
        normal = _unit(normal - normal.dot(direc) * direc)
        perp = np.cross(normal, direc)
        rgba = self._jitter(LEAF_RGBA, 0.05)
        tip = anchor + length_m * direc
        geoms = [capsule(anchor, tip, 0.0028, rgba)]
        for k in range(n_leaflets):
            t = 0.35 + 0.65 * (k + 1) / n_leaflets
            side = 0.0 if k == n_leaflets - 1 else (1.0 if k % 2 == 0 else -1.0)
            ang = side * rng.uniform(0.5, 0.9)
            u = np.cos(ang) * direc + np.sin(ang) * perp
            a_len = rng.uniform(*leaflet_m)
            b_len = a_len * rng.uniform(0.45, 0.6)
            centre = anchor + t * length_m * direc + u * a_len * 0.9
            geoms.append(Geom("ellipsoid", tuple(centre), (a_len, b_len, 0.0015),
                              quat_from_axes(u, np.cross(normal, u), normal), rgba))
        leaf = Leaf(tuple(anchor), dens.leaf_stiffness_nm_per_rad * rng.uniform(0.8, 1.25),
                    dens.leaf_damping_nms_per_rad)
        return self._add("leaf", plant + 1, plant, geoms, leaf=leaf)

    def random_leaf(self, plant: int) -> int:
        rng = self.rng
        z = rng.uniform(0.25, 0.85) + CANOPY_Z0_M
        s = rng.choice([-1.0, 1.0])
        gamma, droop = rng.uniform(0.25, 0.9), rng.uniform(0.3, 0.9)
        dir_h = np.array([-np.sin(gamma), s * np.cos(gamma), 0.0])
        direc = np.cos(droop) * dir_h + np.array([0.0, 0.0, -np.sin(droop)])
        return self.add_leaf(plant, self.stem_point(plant, z), direc, rng.uniform(0.16, 0.26),
                             int(rng.integers(3, 6)), (0.035, 0.055))

    # ---------------------------------------------------------------- the row
    def build_row(self) -> None:
        rng, dens = self.rng, self.dens
        for i in range(dens.plants):
            y = (i - (dens.plants - 1) / 2) * dens.plant_spacing_m + rng.uniform(-0.04, 0.04)
            x = ROW_X_M + rng.uniform(-0.02, 0.02)
            a = np.array([x, y, FLOOR_Z_M])
            b = np.array([x + rng.uniform(-0.04, 0.04), y + rng.uniform(-0.06, 0.06), TOP_Z_M])
            r = rng.uniform(0.006, 0.009)
            self._stems.append((a, b, r))
            self._add("stem", None, i, [capsule(a, b, r, self._jitter(STEM_RGBA, 0.04))])
        for i in range(dens.plants):
            for _ in range(int(rng.integers(dens.trusses_per_plant[0],
                                            dens.trusses_per_plant[1] + 1))):
                n = int(rng.integers(dens.fruits_per_truss[0], dens.fruits_per_truss[1] + 1))
                self.add_truss(i, rng.uniform(0.30, 0.62) + CANOPY_Z0_M, n, (0.015, 0.05))
        for i in range(dens.plants):
            for _ in range(int(rng.integers(dens.leaves_per_plant[0],
                                            dens.leaves_per_plant[1] + 1))):
                self.random_leaf(i)
