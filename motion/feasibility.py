"""The feasibility gate: screen a verified plan against the robot and the 3-D scene.

Section 3.4.3: every primitive of the plan gets its goal poses (Eqs. 26-28), an IK
solution within the joint limits (Eq. 29), collision checks against the rigid plant and
the robot itself, and a collision-free OMPL path from the state the previous steps left.
A primitive that fails is rejected with ``feasibility`` violations, which the LLM repair
loop and the ASP re-planner consume. Usage::

    gate = FeasibilityGate.create(robot=None, seed=0)
    report = gate.screen(plan, scene)          # raw JSON dicts
    report.feasible, report.violations, report.to_json(), report.to_text()
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from agrilogic.errors import InputError
from agrilogic.violation import Violation
from motion.camera import D435I_1280X720, FloatArray, Intrinsics, camera_from_scene
from motion.clearing import PUSH_DIRECTIONS
from motion.collision import SAFETY_MARGIN_M, CollisionWorld, leaf_obstacles, obstacles_from_scene
from motion.ik import IKConfig
from motion.planning import PlanningConfig
from motion.primitives import ALPHA_M, DELTA_APP_M, PRECONTACT_M, camera_facing_rotation
from motion.push import screen_push
from motion.robot import RobotConfig, RobotModel, load_robot
from motion.scene3d import SceneGeometry, reconstruct
from motion.screening import ActionResult, Context, screen_approach, violation

# What the planners call: (plan, scene) -> violations.
Callback = Callable[[Mapping[str, Any], Mapping[str, Any]], tuple[Violation, ...]]


# How often a plan is re-screened with a feasible push's next direction after a later step
# failed (FeasibilityGate._screen_all).
PUSH_BACKTRACKS = 3


@dataclass(frozen=True)
class GateConfig:
    """Every setting of the gate, with its unit; defaults follow the paper and the RB-Y1.

    Attributes:
        delta_app_m: Δ_app of Eq. (26) [m].
        default_displacement_m: α of Eq. (28) when a push gives no ``displacement`` [m].
        precontact_m: pre-contact stand-off behind the occluder centre [m].
        safety_margin_m: inflation of every rigid plant shape [m].
        segment_step_m: sample spacing on a straight push segment [m].
        roll_rad: roll of the camera-facing TCP orientation about the optical axis.
        mirror_roles: when the plan is infeasible with ``robot.primary_side`` as the
            primary arm, screen it again with the roles swapped (the plan JSON is
            unchanged; the report says which physical arm did what).
        push_direction: ``clearing`` (default: out of the line of sight, motion/clearing.py)
            or ``paper`` (the literal Eq. 27 direction, kept to reproduce the paper).
        sweep_from_view_ray: clearing push only: when no direction started δ_pre behind the
            occluder centre is feasible, try them swept from the target's view ray at the
            occluder's depth (motion/clearing.py).
        avoid_pushed_leaf: clearing push only: the pushing arm's path to an edge start
            (beside the leaf) goes around the leaf it pushes instead of through it, so the
            leaf is not dragged on the way in (motion/push.py).
        intrinsics: camera intrinsics used when the scene's camera block omits them.
    """

    delta_app_m: float = DELTA_APP_M
    default_displacement_m: float = ALPHA_M
    precontact_m: float = PRECONTACT_M
    safety_margin_m: float = SAFETY_MARGIN_M
    segment_step_m: float = 0.01
    roll_rad: float = 0.0
    push_direction: str = "clearing"
    sweep_from_view_ray: bool = True
    mirror_roles: bool = True
    avoid_pushed_leaf: bool = True
    intrinsics: Intrinsics = D435I_1280X720
    ik: IKConfig = field(default_factory=IKConfig)
    planning: PlanningConfig = field(default_factory=PlanningConfig)
    robot: RobotConfig = field(default_factory=RobotConfig)

    def __post_init__(self) -> None:
        if self.push_direction not in PUSH_DIRECTIONS:
            raise ValueError(f"push_direction must be one of {PUSH_DIRECTIONS}, "
                             f"got {self.push_direction!r}")


@dataclass(frozen=True)
class FeasibilityReport:
    """The gate's verdict on one plan: per-action results and all violations."""

    scene_id: str | None
    robot_name: str
    robot_source: str
    seed: int
    camera_source: str
    actions: tuple[ActionResult, ...]
    violations: tuple[Violation, ...]
    total_ms: float
    primary_side: str = "right"  # the physical arm (right/left) that played ``primary``
    mirrored: bool = False  # the roles were swapped because the configured ones failed

    @property
    def sides(self) -> dict[str, str]:
        """Plan arm -> physical side: {"primary": ..., "secondary": ...}."""
        other = "left" if self.primary_side == "right" else "right"
        return {"primary": self.primary_side, "secondary": other}

    @property
    def feasible(self) -> bool:
        """True when no violation of severity ``error`` was found."""
        return not any(v.is_error for v in self.violations)

    def to_json(self) -> dict[str, Any]:
        from motion.report import report_json

        return report_json(self)

    def to_text(self) -> str:
        from motion.report import report_text

        return report_text(self)


@dataclass(frozen=True, eq=False)
class FeasibilityGate:
    """A resolved robot model plus the settings; :meth:`screen` is deterministic per seed."""

    robot: RobotModel
    seed: int = 0
    config: GateConfig = field(default_factory=GateConfig)

    @classmethod
    def create(cls, robot: str | Path | None = None, seed: int = 0,
               config: GateConfig | None = None, **overrides: Any) -> FeasibilityGate:
        """Resolve the robot (``robot`` path, ``$AGRILOGIC_ROBOT``, robot_descriptions,
        embedded) and build the gate. ``overrides`` are :class:`GateConfig` field names,
        plus ``primary_side`` (``right``/``left``).

        Raises:
            RobotModelError, MotionDependencyError: the robot or a dependency is unusable.
            TypeError: an unknown override.
        """
        cfg = config or GateConfig()
        if "primary_side" in overrides:
            cfg = replace(cfg, robot=replace(cfg.robot, primary_side=overrides.pop("primary_side")))
        names = {f.name for f in fields(GateConfig)}
        unknown = sorted(set(overrides) - names)
        if unknown:
            raise TypeError(f"unknown gate settings {unknown}; expected some of {sorted(names)}")
        cfg = replace(cfg, **overrides)
        return cls(load_robot(robot, cfg.robot), seed, cfg)

    def as_callback(self, scene_dir: str | Path | None = None) -> Callback:
        """``(plan, scene) -> violations`` for the planners' repair and re-plan loops.

        Input errors (a malformed camera or depth image) come back as one ``bad_camera`` /
        ``bad_depth`` violation instead of an exception, so the loop can keep going.
        ``scene_dir``: where a relative ``depth_image`` path is resolved (see :meth:`screen`).
        """

        def check(plan: Mapping[str, Any], scene: Mapping[str, Any]) -> tuple[Violation, ...]:
            try:
                return self.screen(plan, scene, scene_dir=scene_dir).violations
            except InputError as exc:
                code = "bad_depth" if "depth" in type(exc).__name__.lower() else "bad_camera"
                return (violation(code, f"the scene cannot be screened: {exc.one_line()}",
                                  None, (), "motion/feasibility.py:screen"),)

        return check

    def screen(self, plan: Mapping[str, Any], scene: Mapping[str, Any],
               scene_dir: str | Path | None = None,
               q_start: FloatArray | None = None) -> FeasibilityReport:
        """Screen every action of ``plan`` in ``scene``, in order, from ``q_start``.

        Args:
            plan, scene: the plan and scene JSON documents (see docs/motion.md).
            scene_dir: where a relative ``depth_image`` path is resolved (default: cwd).
            q_start: the 14-DoF start configuration [rad]; default the model's home pose.

        Raises:
            CameraError, DepthError, SceneError: the camera, a depth source or an object
                is malformed (one-line messages).
        """
        t0 = time.perf_counter()
        cfg, robot = self.config, self.robot
        camera = camera_from_scene(scene, robot.T_base_head_camera, cfg.intrinsics)
        geometry = reconstruct(scene, camera, Path(scene_dir) if scene_dir else None)
        actions = plan.get("actions") or []
        q0 = np.asarray(q_start if q_start is not None else robot.q_home, dtype=np.float64)
        warnings = self._unplaced_warnings(geometry, actions)
        target = plan.get("target_id")
        primary = cfg.robot.primary_side
        results, violations = self._screen_all(geometry, q0, actions, target, primary)
        mirrored = False
        if cfg.mirror_roles and any(v.is_error for v in violations) and not any(
                v.code == "bad_action" for v in violations):
            other = "left" if primary == "right" else "right"
            alt = self._screen_all(geometry, q0, actions, target, other)
            if not any(v.is_error for v in alt[1]):
                (results, violations), primary, mirrored = alt, other, True
        sid = scene.get("scene_id")
        return FeasibilityReport(
            str(sid) if sid is not None else None, robot.name, robot.source, self.seed,
            camera.source, tuple(results), (*warnings, *violations),
            (time.perf_counter() - t0) * 1e3, primary, mirrored)

    def _screen_all(self, geometry: SceneGeometry, q0: FloatArray, actions: list[Any],
                    target: Any, primary_side: str
                    ) -> tuple[tuple[ActionResult, ...], tuple[Violation, ...]]:
        """Screen every action in order with ``primary_side`` as the primary arm.

        When a step fails after a feasible push, the push's next feasible direction is
        tried (up to :data:`PUSH_BACKTRACKS` times; the holding arm may block the other
        arm's approach in one direction and not in another); without success the first
        screening is reported."""
        first = self._screen_once(geometry, q0, actions, target, primary_side, {})
        start: dict[int, int] = {}
        current = first
        for _ in range(PUSH_BACKTRACKS):
            results = current[0]
            bad = next((r for r in results if not r.feasible), None)
            pushes = [r for r in results if bad is not None and r.primitive == "push"
                      and r.feasible and r.step < bad.step]
            if bad is None or not pushes:
                break
            start = {**start, pushes[-1].step: pushes[-1].push_candidates_tried}
            current = self._screen_once(geometry, q0, actions, target, primary_side, start)
        if not any(v.is_error for v in current[1]):
            return current
        return first

    def _screen_once(self, geometry: SceneGeometry, q0: FloatArray, actions: list[Any],
                     target: Any, primary_side: str, push_start: dict[int, int]
                     ) -> tuple[tuple[ActionResult, ...], tuple[Violation, ...]]:
        ctx = self._context(geometry, q0)
        ctx.push_start = dict(push_start)
        roles = replace(self.config.robot, primary_side=primary_side)
        results: list[ActionResult] = []
        violations: list[Violation] = []
        for step, action in enumerate(actions, start=1):
            ctx.timings = {}
            t_step = time.perf_counter()
            result = self._screen_action(ctx, step, action, target, roles)
            timings = {**ctx.timings, "total_ms": (time.perf_counter() - t_step) * 1e3}
            results.append(replace(result, timings_ms=tuple(sorted(timings.items()))))
            violations.extend(result.violations)
        return tuple(results), tuple(violations)

    def _context(self, geometry: SceneGeometry, q0: FloatArray) -> Context:
        import pinocchio as pin

        robot, cfg = self.robot, self.config
        rigid = obstacles_from_scene(geometry, cfg.safety_margin_m)
        world = CollisionWorld(robot, (*rigid, *(leaf_obstacles(geometry)
                                                 if cfg.avoid_pushed_leaf else ())))
        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, np.asarray(robot.q_home))
        shoulders = {a.side: np.array(data.oMf[a.shoulder_frame].translation) for a in robot.arms}
        R_ee = camera_facing_rotation(geometry.camera.z_base, roll_rad=cfg.roll_rad)  # noqa: N806
        return Context(robot, geometry, world, R_ee, q0, self.seed, cfg.ik, cfg.planning,
                       shoulders, cfg.push_direction, cfg.sweep_from_view_ray,
                       cfg.avoid_pushed_leaf)

    def _screen_action(self, ctx: Context, step: int, action: Any,
                       target_id: int | None, roles: RobotConfig) -> ActionResult:
        cfg = self.config
        if not isinstance(action, Mapping):
            return ActionResult(step, "?", "?", "?", None, violations=(violation(
                "bad_action", f"step {step} is not an object", step, (), "motion/feasibility.py"),))
        primitive, arm, oid = action.get("primitive"), action.get("arm"), action.get("object_id")
        try:
            side = roles.side_of(str(arm))
        except ValueError:
            side = "?"
        if primitive not in ("approach", "push") or side == "?" or not isinstance(oid, int):
            return ActionResult(step, str(primitive), str(arm), side, None, violations=(violation(
                "bad_action", f"step {step}: expected primitive approach|push, arm "
                f"primary|secondary and an integer object_id, got {dict(action)}", step, (),
                "motion/feasibility.py:screen"),))
        if primitive == "approach":
            return screen_approach(ctx, step, str(arm), side, oid, cfg.delta_app_m)
        alpha = action.get("displacement", cfg.default_displacement_m)
        if isinstance(alpha, bool) or not isinstance(alpha, int | float) or not alpha > 0:
            return ActionResult(step, "push", str(arm), side, oid, violations=(violation(
                "bad_action", f"step {step}: push displacement must be a positive number of "
                f"metres, got {alpha!r}", step, (oid,), "motion/feasibility.py:screen"),))
        return screen_push(ctx, step, str(arm), side, oid, target_id, float(alpha),
                           cfg.precontact_m, cfg.segment_step_m)

    @staticmethod
    def _unplaced_warnings(geometry: SceneGeometry, actions: list[Any]) -> list[Violation]:
        """Rigid objects no step names but that cannot be placed: warn, they are unchecked."""
        named = {a.get("object_id") for a in actions if isinstance(a, Mapping)}
        out = []
        for p in geometry.problems:
            if p.object_id in named or p.cls == "leaf":
                continue
            out.append(Violation(
                "feasibility", "warning", p.code, f"{p.cls} {p.object_id} is left out of "
                f"collision checking because {p.reason}", (p.object_id,),
                "motion/scene3d.py:reconstruct"))
        return out
