"""The feasibility gate: screen a verified plan against the robot and the 3-D scene.

Section 3.4.3: every primitive of the plan gets its goal poses (Eqs. 26-28), an IK
solution within the joint limits (Eq. 29), collision checks against the rigid plant and
the robot itself, and a collision-free OMPL path from the state the previous steps left.
A primitive that fails is rejected with ``feasibility`` violations, which the LLM repair
loop and the ASP re-planner consume. Usage::

    gate = FeasibilityGate.create(robot=None, seed=0)
    report = gate.screen_plan(plan, scene)     # a typed Plan and an admitted Scene
    report.feasible, report.violations, report.to_json(), report.to_text()
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from agrilogic.errors import AgrilogicError, InputError
from agrilogic.ontology import Ontology
from agrilogic.plan import Action, Plan
from agrilogic.scene import Scene
from agrilogic.violation import Violation
from motion.camera import FloatArray, camera_from_scene
from motion.clearing import CLEARS_MIN, calibrated_clearance, clearance_tier
from motion.collision import CollisionWorld, leaf_obstacles, obstacles_from_scene
from motion.errors import unscreenable_code
from motion.gate_config import MotionGateConfig
from motion.primitives import Goal, camera_facing_rotation
from motion.push import direction_family, screen_push
from motion.report import FeasibilityReport
from motion.robot import RobotConfig, RobotModel, load_robot
from motion.scene3d import SceneGeometry, reconstruct_scene
from motion.screening import ActionResult, Context, approach_goals, screen_approach, violation

__all__ = ["SCREENED_PRIMITIVES", "Callback", "FeasibilityGate", "FeasibilityReport", "MotionGateConfig",
           "unscreenable"]

# What the planners call: (plan, admitted scene) -> violations (agrilogic.planners.base.FeasibilityCallback).
Callback = Callable[[Plan, Scene], tuple[Violation, ...]]
#: The primitives the gate can screen (each moves one arm); the ontology's must all be here.
SCREENED_PRIMITIVES = ("approach", "push")


# How often a plan is re-screened with a feasible push's next direction after a later step
# failed (FeasibilityGate._screen_all).
PUSH_BACKTRACKS = 3


@dataclass(frozen=True, eq=False)
class FeasibilityGate:
    """A resolved robot model plus the settings; :meth:`screen_plan` is deterministic per seed."""

    robot: RobotModel
    seed: int = 0
    config: MotionGateConfig = field(default_factory=MotionGateConfig)
    #: The decision vocabulary (primitives and arms a step may name), from the ontology.
    onto: Ontology = field(default_factory=Ontology.load)

    @classmethod
    def create(cls, robot: str | Path | None = None, seed: int = 0,
               config: MotionGateConfig | None = None, **overrides: Any) -> FeasibilityGate:
        """Resolve the robot (``robot`` path, ``$AGRILOGIC_ROBOT``, robot_descriptions,
        embedded) and build the gate. ``overrides`` are :class:`MotionGateConfig` field names,
        plus ``primary_side`` (``right``/``left``).

        Raises:
            RobotModelError, MotionDependencyError: the robot or a dependency is unusable.
            TypeError: an unknown override.
        """
        cfg = config or MotionGateConfig()
        if "primary_side" in overrides:
            cfg = replace(cfg, robot=replace(cfg.robot, primary_side=overrides.pop("primary_side")))
        names = {f.name for f in fields(MotionGateConfig)}
        unknown = sorted(set(overrides) - names)
        if unknown:
            raise TypeError(f"unknown gate settings {unknown}; expected some of {sorted(names)}")
        cfg = replace(cfg, **overrides)
        return cls(load_robot(robot, cfg.robot), seed, cfg)

    def as_callback(self, scene_dir: str | Path | None = None) -> Callback:
        """``(plan, scene) -> violations`` (typed values) for the planners' repair and re-plan loops.

        Input errors (a malformed camera or depth image) come back as one ``bad_camera`` /
        ``bad_depth`` violation instead of an exception, so the loop can keep going.
        ``scene_dir``: where a relative ``depth_image`` path is resolved (see :meth:`screen_plan`).
        """

        def check(plan: Plan, scene: Scene) -> tuple[Violation, ...]:
            try:
                return self.screen_plan(plan, scene, scene_dir=scene_dir).violations
            except InputError as exc:
                return (unscreenable(exc),)

        return check

    def approach_goals(self, scene: Scene, object_id: int, names: Sequence[str],
                       scene_dir: str | Path | None = None) -> tuple[tuple[str, Goal], ...]:
        """Eq. (26)'s approach pose on ``object_id`` in ``scene`` for each named tool orientation
        (motion/tilt.py), as :meth:`screen_plan` would screen it; ``()`` when the object has no
        3-D position."""
        camera = camera_from_scene(scene.extras, self.robot.T_base_head_camera, self.config.intrinsics)
        geometry = reconstruct_scene(scene, camera, Path(scene_dir) if scene_dir else None)
        obj = geometry.get(object_id)
        if obj is None:
            return ()
        R_ee = camera_facing_rotation(geometry.camera.z_base, roll_rad=self.config.roll_rad)  # noqa: N806
        return approach_goals(R_ee, obj.p_base, self.config.delta_app_m, tuple(names))

    def screen_plan(self, plan: Plan, scene: Scene, scene_dir: str | Path | None = None,
                    q_start: FloatArray | None = None) -> FeasibilityReport:
        """Screen every action of ``plan`` in ``scene``, in order, from ``q_start``.

        Args:
            plan: the typed plan (not necessarily valid: an invalid one is screened all the same).
            scene: the admitted scene; its extras hold the camera block and the depth keys
                (``center_3d``, ``depth``, ``depth_image``; see docs/motion.md).
            scene_dir: where a relative ``depth_image`` path is resolved (default: cwd).
            q_start: the 14-DoF start configuration [rad]; default the model's home pose.

        Raises:
            CameraError, DepthError: the scene's camera block or a depth source is malformed.
        """
        t0 = time.perf_counter()
        camera = camera_from_scene(scene.extras, self.robot.T_base_head_camera, self.config.intrinsics)
        geometry = reconstruct_scene(scene, camera, Path(scene_dir) if scene_dir else None)
        return self._screen(geometry, plan.actions, plan.target_id, scene.scene_id, q_start, t0)

    def _screen(self, geometry: SceneGeometry, actions: Sequence[Action], target: int | None, scene_id: str,
                q_start: FloatArray | None, t0: float) -> FeasibilityReport:
        cfg, robot = self.config, self.robot
        q0 = np.asarray(q_start if q_start is not None else robot.q_home, dtype=np.float64)
        warnings = self._unplaced_warnings(geometry, actions)
        primary = cfg.robot.primary_side
        results, violations = self._screen_all(geometry, q0, actions, target, primary)
        mirrored = False
        if cfg.mirror_roles and any(v.is_error for v in violations) and not any(
                v.code == "bad_action" for v in violations):
            other = "left" if primary == "right" else "right"
            alt = self._screen_all(geometry, q0, actions, target, other)
            if not any(v.is_error for v in alt[1]):
                (results, violations), primary, mirrored = alt, other, True
        elif cfg.push_direction == "ranked" and cfg.clearing_pusher and \
                self._clearance(results) is not None and not any(v.is_error for v in violations):
            # the kept push is predicted not to clear: the other arm as pusher (MotionGateConfig.clearing_pusher)
            other = "left" if primary == "right" else "right"
            alt = self._screen_all(geometry, q0, actions, target, other)
            if not any(v.is_error for v in alt[1]):
                alt_clearance, kept_clearance = self._clearance(alt[0]), self._clearance(results)
                if alt_clearance is None or (kept_clearance is not None and alt_clearance > kept_clearance):
                    (results, violations), primary, mirrored = alt, other, True
        return FeasibilityReport(
            scene_id, robot.name, robot.source, self.seed,
            geometry.camera.source, tuple(results), (*warnings, *violations),
            (time.perf_counter() - t0) * 1e3, primary, mirrored)

    def _clearance(self, results: tuple[ActionResult, ...]) -> float | None:
        """How well the kept pushes are predicted to clear, the worst of them, higher is better: its
        calibrated clearance minus its tier (motion/clearing.py ``clearance_tier``; a direction
        family already tried on that leaf is tier 2 with clearance 0); None when every kept push
        is an edge start predicted to clear (tier 0: nothing for the other arm to improve)."""
        tried = {(o, direction_family(n)) for o, n in self.config.tried_pushes}
        worst: float | None = None
        for r in results:
            if r.primitive != "push" or r.push_candidate is None:
                continue
            pred = float("nan") if r.predicted_clearance is None else r.predicted_clearance
            gain, tier = calibrated_clearance(r.push_candidate, pred), clearance_tier(r.push_candidate, pred)
            if (r.object_id, direction_family(r.push_candidate)) in tried:
                gain, tier = 0.0, 2
            if tier > 0 or gain < CLEARS_MIN:
                score = gain - tier
                worst = score if worst is None else min(worst, score)
        return worst

    def _screen_all(self, geometry: SceneGeometry, q0: FloatArray, actions: Sequence[Action],
                    target: int | None, primary_side: str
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

    def _screen_once(self, geometry: SceneGeometry, q0: FloatArray, actions: Sequence[Action],
                     target: int | None, primary_side: str, push_start: dict[int, int]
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
                       cfg.avoid_pushed_leaf, tool_tilts_deg=cfg.tool_tilts_deg,
                       approach_orientations=cfg.approach_orientations,
                       tried_pushes=frozenset(cfg.tried_pushes))

    def _screen_action(self, ctx: Context, step: int, action: Action,
                       target_id: int | None, roles: RobotConfig) -> ActionResult:
        cfg = self.config
        primitive, arm, oid, alpha = _fields(action, cfg.default_displacement_m)
        try:
            side = roles.side_of(arm)
        except ValueError:
            side = "?"
        vocabulary = tuple(p for p in self.onto.primitives if p in SCREENED_PRIMITIVES)
        if primitive not in vocabulary or arm not in self.onto.arms or side == "?":
            got = {"primitive": primitive, "arm": arm, "object_id": oid}
            return ActionResult(step, primitive, arm, side, None, violations=(violation(
                "bad_action", f"step {step}: expected primitive {'|'.join(vocabulary)}, arm "
                f"{'|'.join(self.onto.arms)} and an integer object_id, got {got}", step, (),
                "motion/feasibility.py:screen"),))
        if primitive == "approach":
            return screen_approach(ctx, step, arm, side, oid, cfg.delta_app_m)
        if not alpha > 0:  # NaN too
            return ActionResult(step, "push", arm, side, oid, violations=(violation(
                "bad_action", f"step {step}: push displacement must be a positive number of "
                f"metres, got {alpha!r}", step, (oid,), "motion/feasibility.py:screen"),))
        return screen_push(ctx, step, arm, side, oid, target_id, alpha,
                           cfg.precontact_m, cfg.segment_step_m)

    @staticmethod
    def _unplaced_warnings(geometry: SceneGeometry, actions: Sequence[Action]) -> list[Violation]:
        """Rigid objects no step names but that cannot be placed: warn, they are unchecked."""
        named = {a.object_id for a in actions}
        out = []
        for p in geometry.problems:
            if p.object_id in named or p.cls == "leaf":
                continue
            out.append(Violation(
                "feasibility", "warning", p.code, f"{p.cls} {p.object_id} is left out of "
                f"collision checking because {p.reason}", (p.object_id,),
                "motion/scene3d.py:reconstruct"))
        return out


def _fields(action: Action, default_alpha_m: float) -> tuple[str, str, int, float]:
    """(primitive, arm, object_id, push displacement [m]) of a step; a step that gives no
    displacement pushes by ``default_alpha_m`` (alpha of Eq. 28)."""
    alpha = action.displacement_m if action.displacement_m is not None else default_alpha_m
    return action.primitive, action.arm, action.object_id, alpha


def unscreenable(exc: AgrilogicError) -> Violation:
    """The one violation of a scene the gate cannot screen at all (a malformed camera block or a
    depth source): its code is the error's own (motion/errors.py ``unscreenable_code``)."""
    return violation(unscreenable_code(exc), f"the scene cannot be screened: {exc.one_line()}",
                     None, (), "motion/feasibility.py:screen")
