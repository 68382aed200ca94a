"""The per-frame function: one RGB-D frame in, one audited decision out.

:func:`plan_frame` is what ``bag plan`` runs on every selected frame, and what a live ROS 2 node
would call from its synchronised image callback (docs/ros.md, "A live node"): scene-graph
prediction with the model ``sgg predict`` uses (the same :class:`perception.model.predict.Predictor`),
every object placed in the camera's optical frame from the depth image (Eq. 24 back-projected,
motion/depth.py:scene_depths), the FACTs (Eq. 19), the plan from the planner ``plan`` dispatches
(:func:`agrilogic.cli.plan_commands.planner_of`, with all of its options), the verifier's verdict
and, with ``--feasibility`` or ``--robot``, the motion gate's screening of the plan.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from agrilogic import confidence
from agrilogic.cli import commands
from agrilogic.cli.plan_commands import planner_of
from agrilogic.errors import InputError
from agrilogic.facts import FactSet, build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.planners.base import Planner, PlannerResult
from agrilogic.scene import CameraJson, scene_from_json
from agrilogic.solver.ruleset import RuleSet
from agrilogic.threads import check_threads
from agrilogic.verify import Verifier
from motion.camera import Intrinsics, back_project
from motion.depth import scene_depths

if TYPE_CHECKING:  # the motion gate loads only with --feasibility or --robot
    from agrilogic.plan import Plan
    from agrilogic.scene import Scene
    from agrilogic.violation import Violation
    from motion.feasibility import FeasibilityGate
    from motion.report import FeasibilityReport


@dataclass(frozen=True)
class CameraModel:
    """A pinhole camera (sensor_msgs/CameraInfo's K) [px] and its optical frame's name."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    frame_id: str
    #: The optical frame's pose in the robot's base [4x4, m] (from /tf_static); None: the robot's head camera.
    T_base_camera: tuple[tuple[float, ...], ...] | None = None

    @property
    def k(self) -> tuple[float, float, float, float]:
        return (self.fx, self.fy, self.cx, self.cy)

    @property
    def intrinsics(self) -> Intrinsics:
        """The motion layer's pinhole model of this camera (checked there: a positive image size)."""
        return Intrinsics(self.width, self.height, self.fx, self.fy, self.cx, self.cy)

    def to_scene(self) -> CameraJson:
        """The scene's ``camera`` block (motion/camera.py:camera_from_scene reads it)."""
        out: CameraJson = {"width": self.width, "height": self.height, "fx": self.fx, "fy": self.fy,
                               "cx": self.cx, "cy": self.cy}
        if self.T_base_camera is not None:
            out["T_base_camera"] = [list(row) for row in self.T_base_camera]
        return out


@dataclass(frozen=True)
class Frame:
    """One RGB-D frame: ``rgb`` uint8 (H, W, 3), ``depth_m`` float32 (H, W) [m] on the same pixel grid."""

    stamp_ns: int
    rgb: np.ndarray
    depth_m: np.ndarray
    camera: CameraModel
    scene_id: str


@dataclass(frozen=True)
class FrameDecision:
    """What one frame decided: the scene graph, FACTs, planner result and the gate's report."""

    stamp_ns: int
    frame_id: str
    scene: dict[str, object]
    facts: FactSet
    result: PlannerResult
    motion: dict[str, object] | None
    timings_ms: dict[str, float]

    def to_json(self) -> dict[str, object]:
        """Everything the decision topics carry (agrilogic/ros/decisions.py builds them from this)."""
        verdict = self.result.verification.to_json() if self.result.verification else None
        return {"stamp_ns": self.stamp_ns, "frame_id": self.frame_id, "scene": self.scene,
                "facts": self.facts.to_json(), "facts_asp": self.facts.to_asp(), "result": self.result.to_json(),
                "verdict": {"accepted": self.result.accepted, "outcome": self.result.outcome,
                            "failure": self.result.failure, **(verdict or {"valid": False, "violations": []})},
                "motion": self.motion, "timings_ms": {k: round(v, 1) for k, v in self.timings_ms.items()}}


def place_objects(scene: dict[str, Any], depth_m: np.ndarray, camera: CameraModel) -> dict[str, object]:
    """Give every object of ``scene`` (changed in place, returned) its depth and ``center_3d`` in the
    optical frame [m] from the depth image; an object with no depth reading keeps none."""
    k = camera.intrinsics
    scene["camera"] = camera.to_scene()
    objects = scene.get("objects", [])
    boxes = [(float(o["bbox"][0]), float(o["bbox"][1]), float(o["bbox"][2]), float(o["bbox"][3])) for o in objects]
    depths = scene_depths(depth_m, boxes, [str(o.get("class", "")) for o in objects])
    for obj, z, (x1, y1, x2, y2) in zip(objects, depths, boxes, strict=True):
        if np.isfinite(z) and z > 0:
            obj["depth"] = round(float(z), 4)
            p = back_project(0.5 * (x1 + x2), 0.5 * (y1 + y2), float(z), k)
            obj["center_3d"] = [round(float(x), 4) for x in p]
    return scene


class FramePipeline:
    """The loaded model, rules, planner and gate, built once from the ``bag plan`` options."""

    def __init__(self, args: argparse.Namespace) -> None:
        from perception.model.predict import Predictor, load_model  # imports torch (the perception extra)
        from perception.shipped import model_tau_det, resolve_model

        threads = getattr(args, "threads", None)
        if threads is not None:
            if threads < 1:
                raise InputError("--threads", f"must be >= 1, got {threads}")
            check_threads(threads, "--threads")  # and at most the CPUs (torch crashes on far more)
            import torch

            torch.set_num_threads(threads)
        self.args = args
        run = resolve_model(args.checkpoint)
        model, _ = load_model(run, getattr(args, "weights", None), "cpu")
        tau = args.tau_det if args.tau_det is not None else model_tau_det(run)
        # a predicted scene is no ground truth: the paper's K_rel (Table 1) unless --k-rel is given
        self.gates = AdmissionConfig(tau, AdmissionConfig().k_rel if args.k_rel is None else args.k_rel)
        self.predictor = Predictor(model, self.gates, name=run.name)
        self.rules: RuleSet = commands.rules_of(args)
        self.verifier = Verifier(self.rules)
        self.gate: FeasibilityGate | None = None
        if args.feasibility or args.robot:
            from agrilogic.cli.gate_args import gate_from_args  # the motion extra, only when asked

            self.gate = gate_from_args(args)
        self._screened: tuple[Plan, Scene, FeasibilityReport] | None = None  # the last (plan, scene, report)
        callback = self._feasibility if (self.gate is not None and args.feasibility) else None
        self.planner: Planner = planner_of(args, self.rules, self.verifier, callback)

    def screen(self, plan: Plan, scene: Scene) -> FeasibilityReport:
        """The motion gate's report of ``plan`` in ``scene``. The gate is deterministic (seeded),
        so the plan the planner's feasibility callback screened last is not screened again for
        the frame's motion block: its report is reused (the same plan and scene objects).

        Raises:
            CameraError, DepthError: the scene's camera block or a depth source is malformed.
        """
        last = self._screened
        if last is not None and last[0] is plan and last[1] is scene:
            return last[2]
        assert self.gate is not None  # screened only with a gate
        report = self.gate.screen_plan(plan, scene)
        self._screened = (plan, scene, report)
        return report

    def _feasibility(self, plan: Plan, scene: Scene) -> tuple[Violation, ...]:
        """The planners' feasibility callback (motion/feasibility.py ``as_callback``), remembering the report."""
        try:
            return tuple(self.screen(plan, scene).violations)
        except InputError:  # the gate's own answer for a scene it cannot screen: one violation
            assert self.gate is not None  # the callback exists only with a gate
            return tuple(self.gate.as_callback()(plan, scene))

    def predict(self, frame: Frame) -> dict[str, object]:
        """The admitted scene of the frame's colour image: ``sgg predict``'s own Predictor and relation
        source (``--relations``; the depth-based ones read the frame's aligned depth image and the
        colour camera's intrinsics) on the image written losslessly (PNG), so both read exactly the
        same pixels."""
        from PIL import Image

        from perception.relations.depth import DepthView
        from perception.relations.scene import predict_scene

        relations = getattr(self.args, "relations", None) or "fused"
        view = None if relations == "learned" else DepthView(frame.depth_m, *frame.camera.k)
        with tempfile.TemporaryDirectory(prefix="agrilogic-frame-") as tmp:
            path = Path(tmp) / f"{frame.scene_id}.png"
            Image.fromarray(frame.rgb).save(path, format="PNG", compress_level=1)
            scene = predict_scene(self.predictor, path, frame.scene_id, relations, view)
        scene["image"] = f"{frame.scene_id}.png"
        return scene


def plan_frame(pipeline: FramePipeline, frame: Frame) -> FrameDecision:
    """Plan on one frame (module docstring); bad input raises a typed error (one line, exit 2)."""
    t0 = time.perf_counter()
    scene = place_objects(pipeline.predict(frame), frame.depth_m, frame.camera)
    t1 = time.perf_counter()
    facts = build_facts(scene_from_json(scene, frame.scene_id), pipeline.gates)
    result = pipeline.planner.plan(facts)
    result = confidence.apply(confidence.ConfidenceConfig(pipeline.args.confidence), pipeline.rules, facts, result)
    t2 = time.perf_counter()
    motion, screening_ms = None, None
    if pipeline.gate is not None and result.plan is not None:
        report = pipeline.screen(result.plan, facts.scene)  # with --feasibility, the planner's screening
        screening_ms = float(report.total_ms)
        camera = frame.camera.T_base_camera or pipeline.gate.robot.T_base_head_camera
        motion = {**report.to_json(), "T_base_camera": np.asarray(camera, dtype=float).round(6).tolist(),
            "joint_names": {a.side: list(a.joint_names) for a in pipeline.gate.robot.arms}}
    t3 = time.perf_counter()
    # motion: the gate's own screening time (also where the planner's screening is reused)
    timings = {"perception": (t1 - t0) * 1e3, "planning": (t2 - t1) * 1e3,
               "motion": screening_ms if screening_ms is not None else (t3 - t2) * 1e3}
    return FrameDecision(frame.stamp_ns, frame.camera.frame_id, scene, facts, result, motion, timings)
