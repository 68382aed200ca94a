"""A simulated trial as a ROS 2 recording (``agrilogic sim run ... --bag OUT``): what a user opens
to watch a trial in Foxglove or RViz, and a recording of known content for the reader's tests.

Topics: the colour image (``rgb8``), the aligned depth image (``16UC1`` [mm], the RealSense
convention, or ``32FC1`` [m]), the camera info, ``/tf_static`` (``base_link`` -> the camera's optical
frame, and -> every robot link of the URDF that does not move: torso, head, arm mounts), ``/tf`` and
``/joint_states`` during execution (``base_link`` -> each arm link, and the 14 arm joints, sampled
every :data:`SAMPLE_EVERY_S` of simulated time), ``/sim/overview`` (the
executor's overview frames, when recorded), and the decision topics of ``bag plan``
(agrilogic/ros/decisions.py) for the scene and plan the trial ran. Stamps: simulated time from
:data:`START_NS` (2026-01-01T00:00:00Z); the observation is at the start, execution follows.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from agrilogic.ros import messages as m
from agrilogic.ros import topics as t
from agrilogic.ros.images import colour_fields, depth_fields
from agrilogic.ros.writer import Item

if TYPE_CHECKING:
    from mujoco import MjData, MjModel

    from agrilogic.sim.bundle import Bundle, SimScene

START_NS = 1_767_225_600 * 10**9
#: Simulated seconds between two /joint_states and /tf samples (50 Hz).
SAMPLE_EVERY_S = 0.02
#: Where execution starts after the observation [ns] (one frame at 30 Hz later).
EXECUTION_OFFSET_NS = 33_333_333


@dataclass
class JointRecorder:
    """Samples the robot's arm joints and bodies while MuJoCo steps (``mujoco.set_mjcb_control``:
    an observer that never writes a control, so the trial runs as it would without it)."""

    sim: SimScene
    every_s: float = SAMPLE_EVERY_S
    names: tuple[str, ...] = ()
    samples: list[tuple[float, np.ndarray, dict[str, tuple[np.ndarray, np.ndarray]]]] = field(default_factory=list)
    #: Every robot link that does not move (torso, head, mounts: the URDF's links outside the arms) in B.
    fixed: dict[str, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        import mujoco

        robot = self.sim.compiled.robot
        model = self.sim.compiled.model
        assert isinstance(model, mujoco.MjModel)  # CompiledScene keeps it as an object
        self.names = tuple(n for side in ("left", "right") for n in robot.arm_joints[side]) if robot else ()
        self._qadr = np.array([model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)]
                               for n in self.names], dtype=int)
        bodies = [b for side in ("left", "right") for b in robot.arm_bodies[side]] if robot else []
        self._bodies = {b: int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, b)) for b in bodies}
        self._root, self._fixed_ids = _robot_tree(model, set(bodies)) if robot else (-1, {})
        self._next = 0.0

    def _in_base(self, data: MjData, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Body ``i``'s pose (position [m], rotation) in the robot's base link (B)."""
        r0, p0 = np.array(data.xmat[self._root]).reshape(3, 3), np.array(data.xpos[self._root])
        return r0.T @ (np.array(data.xpos[i]) - p0), r0.T @ np.array(data.xmat[i]).reshape(3, 3)

    def __call__(self, model: MjModel, data: MjData) -> None:
        if not self.names or data.time + 1e-9 < self._next:
            return
        self._next = data.time + self.every_s
        if not self.fixed:  # the links that never move, once: they go to /tf_static
            self.fixed = {b: self._in_base(data, i) for b, i in self._fixed_ids.items()}
        poses = {b: self._in_base(data, i) for b, i in self._bodies.items()}
        self.samples.append((float(data.time), np.array(data.qpos[self._qadr]), poses))

    def __enter__(self) -> JointRecorder:
        import mujoco

        mujoco.set_mjcb_control(self)
        return self

    def __exit__(self, *exc: object) -> None:
        import mujoco

        mujoco.set_mjcb_control(None)


def _homogeneous(p: np.ndarray, r: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3], out[:3, 3] = r, p
    return out


def camera_items(stamp: int, rgb: np.ndarray, depth_m: np.ndarray, camera: Mapping[str, Any],
                 depth_encoding: str = "16UC1") -> list[Item]:
    """The colour image, the aligned depth image and the camera info of one observation."""
    frame = t.OPTICAL_FRAME
    info = m.camera_info(stamp, frame, int(camera["width"]), int(camera["height"]), float(camera["fx"]),
                         float(camera["fy"]), float(camera["cx"]), float(camera["cy"]))
    return [(stamp, t.SIM_RGB, m.image(stamp, frame, colour_fields(np.asarray(rgb)))),
            (stamp, t.SIM_DEPTH, m.image(stamp, frame, depth_fields(np.asarray(depth_m), depth_encoding))),
            (stamp, t.SIM_INFO, info)]


def _robot_tree(model: MjModel, arm: set[str]) -> tuple[int, dict[str, int]]:
    """The robot's root body id and {name: id} of its other bodies outside ``arm`` (the fixed links)."""
    import mujoco

    from agrilogic.sim.robot_mjcf import ROBOT_BODY

    root = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, ROBOT_BODY))

    def below_root(i: int) -> bool:
        while i > 0 and i != root:
            i = int(model.body_parentid[i])
        return i == root

    fixed = {model.body(i).name: i for i in range(1, model.nbody)
             if i != root and below_root(i) and model.body(i).name not in arm}
    return root, fixed


def static_items(camera: Mapping[str, object], recorder: JointRecorder | None) -> list[Item]:
    """/tf_static: base_link -> the optical frame (the scene's T_base_camera), and -> every robot
    link that does not move (the URDF's links outside the arms, as simulated)."""
    tfs = [m.transform(START_NS, t.BASE_FRAME, t.OPTICAL_FRAME, np.asarray(camera["T_base_camera"], dtype=float))]
    if recorder is not None:
        tfs += [m.transform(START_NS, t.BASE_FRAME, name, _homogeneous(*pose))
                for name, pose in sorted(recorder.fixed.items())]
    return [(START_NS, t.TF_STATIC, m.tf_message(tfs))]


def motion_items(recorder: JointRecorder) -> list[Item]:
    """/joint_states and /tf (base_link -> every arm body) at each sample of the execution."""
    out: list[Item] = []
    for time_s, q, poses in recorder.samples:
        stamp = START_NS + EXECUTION_OFFSET_NS + int(round(time_s * 1e9))
        out.append((stamp, t.JOINT_STATES, m.joint_state(stamp, recorder.names, q)))
        out.append((stamp, "/tf", m.tf_message([m.transform(stamp, t.BASE_FRAME, b, _homogeneous(p, r))
                                                for b, (p, r) in poses.items()])))
    return out


def overview_items(frames: Sequence[np.ndarray], every_s: float) -> list[Item]:
    out: list[Item] = []
    for k, f in enumerate(frames):
        stamp = START_NS + EXECUTION_OFFSET_NS + int(round(k * every_s * 1e9))
        out.append((stamp, "/sim/overview", m.image(stamp, "sim_overview_camera", colour_fields(np.asarray(f)))))
    return out


def write_trial(out: Path, bundle: Bundle, scene: Mapping[str, Any], plan: Mapping[str, object],
                outcome: Mapping[str, object], recorder: JointRecorder | None, frames: Sequence[np.ndarray],
                frame_every_s: float, depth_encoding: str = "16UC1") -> Path:
    """Write the trial recording ``out`` (atomically; agrilogic/ros/writer.py): ``bundle``'s
    observation, the trial's ``scene``, ``plan`` and ``outcome`` (JSON), the recorded joints."""
    from agrilogic.ros.decisions import decision_messages
    from agrilogic.ros.writer import write_recording

    decision = trial_decision(scene, plan, outcome)
    camera = scene.get("camera") or bundle.scene["camera"]
    assert isinstance(camera, Mapping)  # the bundle's scene.json holds its camera block
    items = camera_items(START_NS, bundle.rgb, bundle.depth_m, camera, depth_encoding)
    items += static_items(camera, recorder)
    items += [(START_NS, topic, msg) for topic, msg in decision_messages(decision)]
    if recorder is not None:
        items += motion_items(recorder)
    items += overview_items(frames, frame_every_s)
    return write_recording(out, items)


def trial_decision(scene: Mapping[str, Any], plan: Mapping[str, object], outcome: Mapping[str, object]
                   ) -> dict[str, object]:
    """The decision topics' content for a simulated trial: the scene and plan it ran, the
    verifier's verdict (asp/verify/*.lp) on them, and the execution's outcome."""
    from agrilogic.facts import build_facts
    from agrilogic.gates import AdmissionConfig
    from agrilogic.scene import scene_from_json
    from agrilogic.verify import Verifier

    relations = scene.get("relations") or []
    # a ground-truth graph scores every relation 1.0: keep them all, as sim run's own check does
    facts = build_facts(scene_from_json(dict(scene), "scene.json"), AdmissionConfig(k_rel=max(100, len(relations))))
    check = Verifier().check(facts, dict(plan))
    return {"stamp_ns": START_NS, "frame_id": t.OPTICAL_FRAME, "scene": dict(scene), "facts": facts.to_json(),
            "facts_asp": facts.to_asp(), "result": {"planner": "given", "plan": dict(plan),
                                                     "verification": check.to_json()},
            "verdict": {"accepted": check.valid, "outcome": outcome.get("outcome"), "failure": None,
                        **check.to_json(), "execution": dict(outcome)},
            "motion": None, "timings_ms": {}}
