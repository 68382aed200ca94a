"""The dual-arm robot model: resolution, URDF loading with patches, arms-only reduction.

Resolution order (first that applies wins; see :func:`load_robot`):
``--robot PATH`` → ``$AGRILOGIC_ROBOT`` → ``robot_descriptions.rby1_description`` (only
when installed and its checkout is cached or GitHub answers within 1 s) → the embedded
parametric model (:mod:`motion.embedded`). The torso, head, wheels and fingers are locked
at the configured posture, leaving a 14-DoF model: left arm q[0:7], right arm q[7:14].
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import socket
from dataclasses import dataclass, field, replace
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from agrilogic.native_stderr import NativeLog, quiet_native_stderr
from motion.camera import FloatArray, frozen_array
from motion.embedded import embedded_urdf
from motion.errors import MotionDependencyError, RobotModelError
from motion.selfcollision import DisabledPair, derive_disabled_pairs
from motion.urdf import ShapeSpec, patch_urdf

if TYPE_CHECKING:
    import coal  # the motion extra: imported where a robot is loaded
    import pinocchio as pin

ENV_VAR = "AGRILOGIC_ROBOT"
SIDES = ("left", "right")
# Camera optical frame in the head link frame (x forward, z up → z forward, y down).
R_HEAD_OPTICAL = ((0.0, 0.0, 1.0), (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0))


@dataclass(frozen=True)
class RobotConfig:
    """Postures and frames [rad, m]; the defaults are a ready pose in front of a plant row.

    Attributes:
        torso_rad: torso_0..5, held fixed during screening.
        head_rad: head_0 (pan), head_1 (tilt, positive looks down).
        home_right_rad, home_left_rad: the arms' start configuration (arm_0..6).
        tcp_offset_m: tool-centre point beyond the ``ee_*`` frame along the gripper axis.
        camera_mount_m: optical centre in ``link_head_2`` (RB-Y1 ``head_mount``).
        primary_side: the arm the plan calls ``primary`` (the other is ``secondary``).
    """

    torso_rad: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    head_rad: tuple[float, float] = (0.0, 0.6)
    home_right_rad: tuple[float, ...] = (0.3, -0.15, 0.0, -2.4, 0.0, 1.0, 0.0)
    home_left_rad: tuple[float, ...] = (0.3, 0.15, 0.0, -2.4, 0.0, 1.0, 0.0)
    tcp_offset_m: float = 0.10
    camera_mount_m: tuple[float, float, float] = (0.022, 0.0, 0.04)
    primary_side: str = "right"

    def __post_init__(self) -> None:
        if self.primary_side not in SIDES:
            raise ValueError(f"primary_side must be 'right' or 'left', got {self.primary_side!r}")

    def side_of(self, arm: str) -> str:
        """The physical side (``right``/``left``) of a plan arm (``primary``/``secondary``)."""
        if arm == "primary":
            return self.primary_side
        if arm == "secondary":
            return "left" if self.primary_side == "right" else "right"
        raise ValueError(f"unknown arm {arm!r} (expected primary or secondary)")


@dataclass(frozen=True)
class Arm:
    """One 7-DoF arm of the reduced model: q[q_start:q_start+7], its TCP and shoulder."""

    side: str
    joint_names: tuple[str, ...]
    q_start: int
    tcp_frame: int
    shoulder_frame: int
    reach_m: float

    @property
    def q_slice(self) -> slice:
        return slice(self.q_start, self.q_start + 7)


@dataclass(frozen=True, eq=False)
class RobotModel:
    """The loaded, reduced robot (Pinocchio model + coal collision shapes).

    ``model``/``geom_model`` are Pinocchio objects; treat them as read-only. ``source``
    says where the description came from; ``resolution`` logs each step of the search.
    """

    name: str
    source: str
    model: pin.Model
    geom_model: pin.GeometryModel
    arms: tuple[Arm, Arm]
    q_home: FloatArray
    T_base_head_camera: FloatArray
    disabled_pairs: tuple[DisabledPair, ...]
    config: RobotConfig
    patches: tuple[str, ...] = ()
    resolution: tuple[str, ...] = field(default=())

    def arm(self, side: str) -> Arm:
        return self.arms[SIDES.index(side)]

    @property
    def lower_rad(self) -> FloatArray:
        return frozen_array(self.model.lowerPositionLimit)

    @property
    def upper_rad(self) -> FloatArray:
        return frozen_array(self.model.upperPositionLimit)


def _pin() -> tuple[ModuleType, ModuleType]:
    try:
        import coal
        import pinocchio as pin
    except ImportError as exc:
        raise MotionDependencyError(exc.name or "pinocchio") from None
    return pin, coal


def _shape(coal: ModuleType, spec: ShapeSpec) -> coal.CollisionGeometry:
    if spec.kind == "capsule":
        return coal.Capsule(spec.dims_m[0], spec.dims_m[1])
    if spec.kind == "cylinder":
        return coal.Cylinder(spec.dims_m[0], spec.dims_m[1])
    if spec.kind == "sphere":
        return coal.Sphere(spec.dims_m[0])
    return coal.Box(*spec.dims_m)


def build_robot(urdf_text: str, source: str, config: RobotConfig | None = None) -> RobotModel:
    """Load a URDF text (patched in memory) into the reduced 14-DoF :class:`RobotModel`.

    Raises:
        RobotModelError: the text does not parse or lacks the RB-Y1 arm/head/ee names.
    """
    pin, coal = _pin()
    config = config or RobotConfig()
    native = NativeLog()
    try:
        patched = patch_urdf(urdf_text)
        with quiet_native_stderr() as native:  # urdfdom's own "Error: ... at line N in joint.cpp" lines
            full = pin.buildModelFromXML(patched.xml)
    except (ValueError, RuntimeError) as exc:
        said = next((line.removeprefix("Error:").strip() for line in native.lines if line.startswith("Error:")), "")
        raise RobotModelError(source, " ".join(str(exc).split()) + (f" (urdfdom: {said})" if said else "")) from None
    needed = [f"{s}_arm_{i}" for s in SIDES for i in range(7)]
    needed_frames = ["ee_right", "ee_left", "link_head_2", "link_torso_5"]
    missing = [n for n in needed if not full.existJointName(n)]
    missing += [n for n in needed_frames if not full.existFrame(n)]
    if missing:
        raise RobotModelError(source, f"not an RB-Y1-like dual-arm model: missing {missing}")
    geom = pin.GeometryModel()
    counts: dict[str, int] = {}
    for spec in patched.shapes:
        if not full.existFrame(spec.link):
            continue
        fid = full.getFrameId(spec.link)
        frame = full.frames[fid]
        k = counts[spec.link] = counts.get(spec.link, -1) + 1
        origin = pin.SE3(pin.rpy.rpyToMatrix(*spec.rpy_rad), np.array(spec.xyz_m))
        geom.addGeometryObject(pin.GeometryObject(
            f"{spec.link}/{k}", frame.parentJoint, fid, frame.placement * origin,
            _shape(coal, spec)))
    q_full = pin.neutral(full)
    postures = {**{f"torso_{i}": v for i, v in enumerate(config.torso_rad)},
                "head_0": config.head_rad[0], "head_1": config.head_rad[1]}
    for name, value in postures.items():
        if full.existJointName(name):
            q_full[full.joints[full.getJointId(name)].idx_q] = value
    lock = [j for j in range(1, full.njoints) if full.names[j] not in needed]
    model, [geom] = pin.buildReducedModel(full, [geom], lock, q_full)
    arms = []
    for side in SIDES:
        ee = model.frames[model.getFrameId(f"ee_{side}")]
        # TCP: tcp_offset_m along the gripper axis (-z of ee), z flipped to point forward.
        tcp = pin.SE3(pin.utils.rotate("x", np.pi), np.array([0.0, 0.0, -config.tcp_offset_m]))
        tcp_id = model.addFrame(pin.Frame(f"tcp_{side}", ee.parentJoint, model.getFrameId(
            f"ee_{side}"), ee.placement * tcp, pin.FrameType.OP_FRAME))
        joints = tuple(f"{side}_arm_{i}" for i in range(7))
        ids = [model.getJointId(n) for n in joints]
        reach = sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in ids[1:])
        reach += float(np.linalg.norm(model.frames[tcp_id].placement.translation))
        arms.append(Arm(side, joints, int(model.joints[ids[0]].idx_q), int(tcp_id),
                        int(model.getFrameId(f"link_{side}_arm_0")), reach))
    q_home = np.zeros(model.nq)
    q_home[arms[0].q_slice], q_home[arms[1].q_slice] = config.home_left_rad, config.home_right_rad
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    mount = pin.SE3(np.array(R_HEAD_OPTICAL), np.array(config.camera_mount_m))
    T_cam = (data.oMf[model.getFrameId("link_head_2")] * mount).homogeneous  # noqa: N806
    disabled = derive_disabled_pairs(full, model, geom, pin.neutral(model))
    names = {(d.first, d.second) for d in disabled}
    objects = list(geom.geometryObjects)
    for i in range(len(objects)):
        for j in range(i + 1, len(objects)):
            if (objects[i].name, objects[j].name) not in names:
                geom.addCollisionPair(pin.CollisionPair(i, j))
    return RobotModel(
        name=str(full.name), source=source, model=model, geom_model=geom,
        arms=(arms[0], arms[1]), q_home=frozen_array(q_home),
        T_base_head_camera=frozen_array(T_cam),
        disabled_pairs=disabled, config=config, patches=patched.patches)


def _from_robot_descriptions(timeout_s: float = 1.0) -> Path:
    """The cached or downloadable ``robot_descriptions`` RB-Y1 URDF; raises if unavailable."""
    if importlib.util.find_spec("robot_descriptions") is None:
        raise LookupError("robot_descriptions is not installed")
    cache = Path(os.environ.get("ROBOT_DESCRIPTIONS_CACHE", "~/.cache/robot_descriptions"))
    if not any(cache.expanduser().glob("rby1*")):
        # Not cached: importing would clone from GitHub. Fail fast when offline.
        socket.create_connection(("github.com", 443), timeout=timeout_s).close()
    module = importlib.import_module("robot_descriptions.rby1_description")
    return Path(module.URDF_PATH)


def load_robot(robot: str | os.PathLike[str] | None = None,
               config: RobotConfig | None = None) -> RobotModel:
    """Resolve and load the robot model (order in the module docstring).

    Raises:
        RobotModelError: an explicitly named file (argument or ``$AGRILOGIC_ROBOT``) is
            missing or unusable. The automatic steps fall through instead.
    """
    log: list[str] = []
    for label, value in (("--robot", robot), (f"${ENV_VAR}", os.environ.get(ENV_VAR))):
        if value:
            path = Path(value)
            if not path.is_file():
                raise RobotModelError(f"{label} {path}", "file not found")
            text = path.read_text(encoding="utf-8")
            loaded = build_robot(text, f"{label} {path}", config)
            return _with_log(loaded, [*log, f"{label}: {path}"])
        log.append(f"{label}: not given")
    try:
        path = _from_robot_descriptions()
        loaded = build_robot(path.read_text(encoding="utf-8"), f"robot_descriptions {path}", config)
        return _with_log(loaded, [*log, f"robot_descriptions: {path}"])
    except Exception as exc:  # noqa: BLE001 - any failure here means "fall through"
        log.append(f"robot_descriptions: unavailable ({' '.join(str(exc).split())})")
    return _with_log(build_robot(embedded_urdf(), "embedded", config), [*log, "embedded default"])


def _with_log(model: RobotModel, log: list[str]) -> RobotModel:
    return replace(model, resolution=tuple(log))
