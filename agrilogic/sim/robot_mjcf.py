"""The motion layer's robot URDF as a MuJoCo body tree for the greenhouse scene.

The URDF is the one the feasibility gate loaded (the embedded parametric model from
``motion.embedded`` or the RB-Y1 file), so the simulated arms are the arms the plan was
verified on. Conversion, all in memory (the file on disk is never changed or copied):

1. ``motion.urdf.patch_urdf`` gives the collision shapes exactly as the gate builds them
   (RB-Y1 ``<capsule>`` elements are recorded with their radius and cylinder length).
2. Every joint outside the two 7-DoF arms (wheels, torso, head, fingers) is locked at the
   motion layer's posture (``RobotConfig.torso_rad``/``head_rad``; others at 0) by
   folding its angle into the joint origin and making it ``fixed``.
3. Visual meshes and collision elements are dropped; MuJoCo compiles the rest
   (``MjSpec.from_string``, URDF inertials kept, bodies kept unfused), and its body
   tree is re-emitted as MJCF.
4. The recorded shapes come back as MuJoCo geoms: capsules (and any cylinder, sphere,
   box) in the arm links, with collision bits per arm; torso and head shapes are drawn
   only. A ``tcp_<side>`` site sits at the gate's TCP (``tcp_offset_m`` beyond ``ee_*``).

Every robot body is gravity-compensated; the arm joints get position actuators
(``act_<joint>``). All robot geoms are in the tool geom group, which observation
renders hide.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agrilogic.errors import InputError
from agrilogic.sim.collision_bits import LEAF_BITS, LEFT_ARM_BITS, RIGID_BITS, TOOL_BITS, TOOL_GROUP
from agrilogic.sim.plants import quat_from_axes
from motion.embedded import embedded_urdf
from motion.robot import SIDES, RobotConfig
from motion.urdf import ShapeSpec, patch_urdf

ROBOT_BODY = "base"


@dataclass(frozen=True)
class ServoConfig:
    """Position servos on the arm joints: stiffness [N m/rad], damping ratio, armature."""

    kp_nm_per_rad: float = 400.0
    dampratio: float = 1.0
    armature_kgm2: float = 0.05
    joint_damping_nms: float = 0.5


@dataclass(frozen=True)
class RobotMJCF:
    """The robot's MJCF body tree (XML text) and what the executor needs to drive it."""

    name: str
    source: str
    body_xml: str
    arm_joints: dict[str, tuple[str, ...]]  # side -> its 7 joint names
    arm_bodies: dict[str, tuple[str, ...]]  # side -> bodies whose geoms belong to that arm
    shapes: tuple[ShapeSpec, ...]
    servo: ServoConfig
    home: dict[str, tuple[float, ...]]  # side -> the motion layer's home arm posture [rad]

    def apply_home(self, model: object, data: object) -> None:
        """Put both arms at the home posture (qpos) with their servos holding it (ctrl).

        (Not via ``qpos0``: MuJoCo measures hinge angles from qpos0, so changing it would
        move the joints' zero.)"""
        import mujoco

        for side in SIDES:
            for joint, q in zip(self.arm_joints[side], self.home[side], strict=True):
                j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
                a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"act_{joint}")
                data.qpos[model.jnt_qposadr[j]] = q  # type: ignore[attr-defined]
                data.ctrl[a] = q  # type: ignore[attr-defined]

def urdf_text_for(source: str) -> str:
    """The URDF text behind a ``RobotModel.source`` (``embedded`` or ``<label> <path>``)."""
    if source == "embedded":
        return embedded_urdf()
    path = Path(source.split(" ", 1)[1] if " " in source else source)
    try:
        return path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(str(path), f"cannot read the robot model ({exc.strerror})") from None


def _rpy_matrix(rpy: tuple[float, float, float]) -> np.ndarray:
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    out: np.ndarray = rz @ ry @ rx
    return out


def _matrix_rpy(m: np.ndarray) -> tuple[float, float, float]:
    pitch = math.atan2(-m[2, 0], math.hypot(m[2, 1], m[2, 2]))
    return (math.atan2(m[2, 1], m[2, 2]), pitch, math.atan2(m[1, 0], m[0, 0]))


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    a = axis / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    out: np.ndarray = np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
    return out


def _quat(m: np.ndarray) -> tuple[float, ...]:
    return quat_from_axes(m[:, 0], m[:, 1], m[:, 2])


def _triple(text: str | None) -> tuple[float, float, float]:
    v = [float(x) for x in (text or "0 0 0").split()]
    return (v[0], v[1], v[2])


def _f(values: object) -> str:
    return " ".join(f"{float(x):.6g}" for x in values)  # type: ignore[attr-defined]


def _lock_joints(root: ET.Element, keep: set[str], config: RobotConfig) -> None:
    """Fold every joint not in ``keep`` into a fixed joint at its configured posture."""
    posture = {**{f"torso_{i}": v for i, v in enumerate(config.torso_rad)},
               "head_0": config.head_rad[0], "head_1": config.head_rad[1]}
    for joint in root.iter("joint"):
        name, kind = joint.get("name", ""), joint.get("type", "fixed")
        if name in keep or kind == "fixed":
            continue
        value = float(posture.get(name, 0.0))
        axis_el = joint.find("axis")
        axis = np.asarray(_triple(axis_el.get("xyz") if axis_el is not None else "1 0 0"))
        origin = joint.find("origin")
        if origin is None:
            origin = ET.SubElement(joint, "origin")
        xyz = np.asarray(_triple(origin.get("xyz")))
        rot = _rpy_matrix(_triple(origin.get("rpy")))
        if kind in ("revolute", "continuous"):
            rot = rot @ _axis_angle(axis, value)
        elif kind == "prismatic":
            xyz = xyz + rot @ (axis / np.linalg.norm(axis)) * value
        origin.set("xyz", _f(xyz))
        origin.set("rpy", _f(_matrix_rpy(rot)))
        joint.set("type", "fixed")
        for child in [c for c in joint if c.tag not in ("parent", "child", "origin")]:
            joint.remove(child)


def _subtree(body: ET.Element) -> list[ET.Element]:
    return list(body.iter("body"))


def build_robot_mjcf(urdf_text: str, source: str, config: RobotConfig | None = None,
                     servo: ServoConfig | None = None) -> RobotMJCF:
    """Convert the URDF (see the module docstring); raises InputError if it cannot be used."""
    import mujoco

    config, servo = config or RobotConfig(), servo or ServoConfig()
    try:
        patched = patch_urdf(urdf_text)
        root = ET.fromstring(patched.xml)
    except (ValueError, ET.ParseError) as exc:
        raise InputError(source, f"not a usable robot URDF ({exc})") from None
    arm_joints = {s: tuple(f"{s}_arm_{i}" for i in range(7)) for s in SIDES}
    keep = {j for js in arm_joints.values() for j in js}
    present = {j.get("name") for j in root.iter("joint")}
    missing = sorted(keep - present)
    if missing:
        raise InputError(source, f"not an RB-Y1-like dual-arm model: missing joints {missing}")
    _lock_joints(root, keep, config)
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for el in link.findall(tag):
                link.remove(el)
    for el in root.findall("mujoco"):
        root.remove(el)
    ext = ET.SubElement(root, "mujoco")
    ET.SubElement(ext, "compiler", angle="radian", fusestatic="false", discardvisual="true",
                  boundmass="0.05", boundinertia="0.0005")
    try:
        spec = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
        spec.compile()
        mj_root = ET.fromstring(spec.to_xml())
    except Exception as exc:  # noqa: BLE001 - MuJoCo raises ValueError/RuntimeError variants
        raise InputError(source, f"MuJoCo cannot compile the robot URDF "
                                 f"({' '.join(str(exc).split())})") from None
    world = mj_root.find("worldbody")
    base = None if world is None else world.find(f"body[@name='{ROBOT_BODY}']")
    if base is None:
        raise InputError(source, f"the robot URDF has no root link named {ROBOT_BODY!r}")
    bodies = {b.get("name"): b for b in _subtree(base)}
    for name in ("ee_right", "ee_left"):
        if name not in bodies:
            raise InputError(source, f"the robot URDF has no link {name!r}")
    arm_bodies = {s: tuple(str(b.get("name")) for b in _subtree(bodies[f"link_{s}_arm_0"]))
                  for s in SIDES}
    side_of = {b: s for s, names in arm_bodies.items() for b in names}
    arm_bits = {"right": TOOL_BITS, "left": LEFT_ARM_BITS}
    colours = {"right": "0.95 0.55 0.10 1", "left": "0.20 0.50 0.95 1"}
    counts: dict[str, int] = {}
    for shape in patched.shapes:
        body = bodies.get(shape.link)
        if body is None:
            continue
        k = counts[shape.link] = counts.get(shape.link, -1) + 1
        side = side_of.get(shape.link)
        attrs = {"name": f"robot_{shape.link}_{k}", "group": str(TOOL_GROUP),
                 "pos": _f(shape.xyz_m), "quat": _f(_quat(_rpy_matrix(shape.rpy_rad)))}
        if shape.kind in ("capsule", "cylinder"):
            attrs.update(type=shape.kind, size=_f((shape.dims_m[0], shape.dims_m[1] / 2)))
        elif shape.kind == "sphere":
            attrs.update(type="sphere", size=_f(shape.dims_m[:1]))
        else:
            attrs.update(type="box", size=_f(np.asarray(shape.dims_m) / 2))
        if side is None:  # torso / head: drawn, not colliding (self-contact is the gate's)
            attrs.update(rgba="0.82 0.82 0.84 1", contype="0", conaffinity="0")
        else:
            other = arm_bits["left" if side == "right" else "right"]
            attrs.update(rgba=colours[side], contype=str(arm_bits[side]),
                         conaffinity=str(RIGID_BITS | LEAF_BITS | other))
        body.insert(0, ET.Element("geom", attrs))
    for side in SIDES:  # the gate's TCP: tcp_offset_m along -z of ee_<side>, z flipped
        bodies[f"ee_{side}"].append(ET.Element("site", {
            "name": f"tcp_{side}", "pos": f"0 0 {-config.tcp_offset_m:.6g}", "quat": "0 1 0 0",
            "size": "0.008", "rgba": "1 1 0 1", "group": str(TOOL_GROUP)}))
    for body in bodies.values():
        body.set("gravcomp", "1")
        if body.find("inertial") is None and body.find("geom") is None:
            body.insert(0, ET.Element("inertial", {"pos": "0 0 0", "mass": "0.05",
                                                   "diaginertia": "0.0005 0.0005 0.0005"}))
        for joint in body.findall("joint"):
            joint.set("armature", f"{servo.armature_kgm2:.6g}")
            joint.set("damping", f"{servo.joint_damping_nms:.6g}")
    base.set("pos", "0 0 0")
    ET.indent(base)
    return RobotMJCF(str(mj_root.get("model", "robot")), source,
                     ET.tostring(base, encoding="unicode"), arm_joints, arm_bodies,
                     patched.shapes, servo,
                     {"right": tuple(config.home_right_rad), "left": tuple(config.home_left_rad)})



def add_robot(world: ET.Element, actuators: ET.Element, robot: RobotMJCF) -> None:
    """Insert the robot's base body at B's origin and a position servo per arm joint."""
    world.append(ET.fromstring(robot.body_xml))
    for side in SIDES:
        for joint in robot.arm_joints[side]:
            ET.SubElement(actuators, "position", name=f"act_{joint}", joint=joint,
                          kp=f"{robot.servo.kp_nm_per_rad:.6g}",
                          dampratio=f"{robot.servo.dampratio:.6g}")
