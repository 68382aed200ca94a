"""MJCF for a canopy: the row, the cart, the head camera and the arms.

Build (``build_mjcf`` returns the XML text) is kept apart from compiling
(``compile_scene``), so the XML can be inspected or saved. ``arms`` picks what acts:
``"proxy"`` (two fingertip tools on slide joints, the kinematic proxy) or ``"robot"``
(the motion layer's URDF via :mod:`agrilogic.sim.robot_mjcf`, base at B's origin).

Collision bits and the hidden geom group of the arms: :mod:`agrilogic.sim.collision_bits`.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from agrilogic.errors import InputError
from agrilogic.sim.canopy import Canopy
from agrilogic.sim.collision_bits import LEAF_BITS, RIGID_BITS, TOOL_BITS, TOOL_GROUP
from agrilogic.sim.plants import FLOOR_Z_M
from agrilogic.sim.rig import CAMERA_POS_B, T_BASE_CAMERA
from agrilogic.sim.robot_mjcf import RobotMJCF, add_robot

D435I_FOVY_DEG = 42.5  # vertical field of view of the D435i colour stream (~69.4 deg horizontal)
TOOL_HOME_B = {"primary": (0.20, -0.24, 0.95), "secondary": (0.20, 0.24, 0.95)}
TOOL_RADIUS_M = 0.010  # fingertip of the kinematic arm proxy
TOOL_LENGTH_M = 0.04
SHAFT_LENGTH_M = 0.25  # drawn only (no collision): the proxy has no arm links


@dataclass(frozen=True)
class SceneSpec:
    """The compiled-model inputs: XML text and, per geom name order, the part id (0 = none)."""

    xml: str
    width: int
    height: int


def _f(v: object) -> str:
    if isinstance(v, (tuple, list, np.ndarray)):
        return " ".join(f"{float(x):.6g}" for x in v)
    return f"{float(v):.6g}"  # type: ignore[arg-type]


def _xyaxes(pos: np.ndarray, target: np.ndarray) -> str:
    fwd = (target - pos) / np.linalg.norm(target - pos)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, fwd)
    return _f(np.concatenate([right, up]))


ARMS_MODES = ("proxy", "robot")
OVERVIEW_POS_B = (-0.05, -1.45, 1.8)
OVERVIEW_TARGET_B = (0.45, 0.0, 1.0)


def build_mjcf(canopy: Canopy, width: int = 1280, height: int = 720, arms: str = "proxy",
               robot: RobotMJCF | None = None) -> SceneSpec:
    """The MJCF text for ``canopy`` rendered at ``width`` x ``height`` with ``arms``."""
    if arms not in ARMS_MODES:
        raise InputError("--arms", f"unknown arms {arms!r} (expected proxy or robot)")
    if arms == "robot" and robot is None:
        raise InputError("--arms", "arms 'robot' needs a robot model")
    light = canopy.lighting
    root = ET.Element("mujoco", model=f"greenhouse-{canopy.scenario}-{canopy.seed}")
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    ET.SubElement(root, "option", timestep="0.002", integrator="implicitfast")
    vis = ET.SubElement(root, "visual")
    ET.SubElement(vis, "global", offwidth=str(max(width, 640)), offheight=str(max(height, 360)))
    ET.SubElement(vis, "headlight", ambient=_f([light.ambient] * 3),
                  diffuse=_f([0.25] * 3), specular="0.05 0.05 0.05")
    ET.SubElement(vis, "map", znear="0.01", zfar="40")
    ET.SubElement(vis, "quality", shadowsize="0")
    asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "texture", name="soil", type="2d", builtin="checker", width="64",
                  height="64", rgb1="0.42 0.36 0.28", rgb2="0.38 0.33 0.26")
    ET.SubElement(asset, "material", name="soil", texture="soil", texrepeat="60 60")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", friction="0.6 0.005 0.0001",
                  solref="0.004 1")
    world = ET.SubElement(root, "worldbody")
    az, el = light.key_azimuth_rad, light.key_elevation_rad
    key_dir = -np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    key_dir[0] = abs(key_dir[0])
    ET.SubElement(world, "light", name="key", directional="true", castshadow="false",
                  pos="0 0 3", dir=_f(key_dir), diffuse=_f([light.key_diffuse] * 3))
    ET.SubElement(world, "light", name="fill", directional="true", castshadow="false",
                  pos="0 0 3", dir="1 0 -0.3", diffuse="0.2 0.2 0.2")
    ET.SubElement(world, "geom", name="floor", type="plane", pos=_f([0, 0, FLOOR_Z_M]),
                  size="30 30 0.1", material="soil")
    dx, dy = canopy.placement_m  # the greenhouse film moves with the row (cart placement)
    ET.SubElement(world, "geom", name="film", type="box", pos=_f([2.6 + dx, dy, 0.5]),
                  size="0.01 6 3",
                  rgba="0.86 0.88 0.86 1")
    ET.SubElement(world, "geom", name="cart", type="box", pos=_f([-0.1, 0, FLOOR_Z_M / 2]),
                  size=_f([0.35, 0.35, abs(FLOOR_Z_M) / 2 - 0.005]), rgba="0.55 0.55 0.58 1")
    if arms == "proxy":
        ET.SubElement(world, "geom", name="torso", type="box", pos="-0.05 0 0.7",
                      size="0.1 0.15 0.7", rgba="0.85 0.85 0.85 1", group=str(TOOL_GROUP))
    # The head camera (motion.robot's default head pose); MuJoCo cameras look along -z
    # with y up, the optical frame along +z with y down.
    xy = np.concatenate([T_BASE_CAMERA[:3, 0], -T_BASE_CAMERA[:3, 1]])
    ET.SubElement(world, "camera", name="d435i", pos=_f(CAMERA_POS_B), xyaxes=_f(xy),
                  fovy=_f(D435I_FOVY_DEG))
    ET.SubElement(world, "geom", name="d435i_housing", type="box", group=str(TOOL_GROUP),
                  pos=_f(CAMERA_POS_B - 0.0135 * T_BASE_CAMERA[:3, 2]), size="0.0125 0.045 0.0125",
                  rgba="0.15 0.15 0.17 1")
    view_pos = np.array(OVERVIEW_POS_B)
    ET.SubElement(world, "camera", name="overview", pos=_f(view_pos),
                  xyaxes=_xyaxes(view_pos, np.array(OVERVIEW_TARGET_B)), fovy="50")
    for part in canopy.parts:
        if part.leaf is None:
            for k, g in enumerate(part.geoms):
                ET.SubElement(world, "geom", name=f"p{part.part_id}_g{k}", type=g.kind,
                              pos=_f(g.pos), size=_f(g.size), quat=_f(g.quat), rgba=_f(g.rgba),
                              contype=str(RIGID_BITS))
            continue
        anchor = np.asarray(part.leaf.anchor)
        body = ET.SubElement(world, "body", name=f"leaf{part.part_id}", pos=_f(anchor),
                             gravcomp="1")
        ET.SubElement(body, "joint", name=f"leafjoint{part.part_id}", type="ball",
                      stiffness=_f(part.leaf.stiffness_nm_per_rad),
                      damping=_f(part.leaf.damping_nms_per_rad), armature="0.00002")
        for k, g in enumerate(part.geoms):
            ET.SubElement(body, "geom", name=f"p{part.part_id}_g{k}", type=g.kind,
                          pos=_f(np.asarray(g.pos) - anchor), size=_f(g.size), quat=_f(g.quat),
                          rgba=_f(g.rgba), contype=str(LEAF_BITS), mass="0.002")
    actuators = ET.SubElement(root, "actuator")
    if arms == "robot":
        add_robot(world, actuators, robot)  # type: ignore[arg-type]
    else:
        _add_proxy_tools(world, actuators)
    ET.indent(root)
    return SceneSpec(ET.tostring(root, encoding="unicode"), width, height)


def _add_proxy_tools(world: ET.Element, actuators: ET.Element) -> None:
    """The kinematic proxy: a fingertip per arm on three slide servos, shaft drawn only."""
    for arm, home in TOOL_HOME_B.items():
        body = ET.SubElement(world, "body", name=f"tool_{arm}", pos=_f(home), gravcomp="1")
        for axis, vec in zip("xyz", ("1 0 0", "0 1 0", "0 0 1"), strict=True):
            ET.SubElement(body, "joint", name=f"{arm}_{axis}", type="slide", axis=vec,
                          range="-1.5 1.5", damping="2")
            ET.SubElement(actuators, "position", name=f"{arm}_{axis}", joint=f"{arm}_{axis}",
                          kp="600", kv="30")
        rgba = "0.95 0.55 0.1 1" if arm == "primary" else "0.15 0.45 0.95 1"
        ET.SubElement(body, "geom", name=f"tool_{arm}", type="capsule",
                      fromto=_f([-TOOL_LENGTH_M, 0, 0, 0, 0, 0]), size=_f(TOOL_RADIUS_M),
                      rgba=rgba, mass="0.4", contype=str(TOOL_BITS),
                      conaffinity=str(RIGID_BITS | TOOL_BITS | LEAF_BITS), group=str(TOOL_GROUP))
        ET.SubElement(body, "geom", name=f"shaft_{arm}", type="capsule", mass="0.01",
                      fromto=_f([-SHAFT_LENGTH_M, 0, 0, -TOOL_LENGTH_M, 0, 0]),
                      size=_f(TOOL_RADIUS_M * 0.8), rgba="0.7 0.7 0.72 1", group=str(TOOL_GROUP))


@dataclass(frozen=True)
class CompiledScene:
    """A compiled model plus lookups: ``geom_part[g]`` is the part id of geom g (0 = none)."""

    model: object  # mujoco.MjModel
    geom_part: np.ndarray
    canopy: Canopy
    width: int
    height: int
    arms: str = "proxy"
    robot: RobotMJCF | None = None


def compile_scene(canopy: Canopy, width: int = 1280, height: int = 720, arms: str = "proxy",
                  robot: RobotMJCF | None = None) -> CompiledScene:
    """Compile the MJCF for ``canopy`` and index its geoms by part id."""
    import mujoco

    spec = build_mjcf(canopy, width, height, arms, robot)
    model = mujoco.MjModel.from_xml_string(spec.xml)
    geom_part = np.zeros(model.ngeom + 1, dtype=np.int32)
    for g in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if name.startswith("p") and "_g" in name:
            geom_part[g] = int(name[1:name.index("_g")])
    geom_part.setflags(write=False)
    return CompiledScene(model, geom_part, canopy, width, height, arms, robot)
