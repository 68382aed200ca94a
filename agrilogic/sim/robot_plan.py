"""Executing a verified plan with the real robot model: gate, then servo tracking.

0. A plan the simulator cannot execute (:mod:`agrilogic.sim.executable`; the proxy's
   reach sphere aside) aborts with ``abort_code="invalid_plan"`` before the gate.
1. The plan is screened by ``motion.feasibility.FeasibilityGate`` on the admitted scene
   (the vision-derived geometry, ``T_base_camera`` in the robot's base frame = B). Any
   error-severity violation aborts the trial with ``abort_code="infeasible"``; the
   reasons are the gate's messages.
2. Both arms start at the gate's home posture. For each action, in order, the acting
   arm tracks the gate's joint path (:func:`agrilogic.sim.track.stop_at_waypoints`,
   peak joint speed ``joint_speed_rad_s``); for a push it then tracks the gate's joint
   samples of the straight Cartesian segment (:func:`agrilogic.sim.track.along_line`,
   peak TCP speed ``contact_speed_m_s``) and the scene is re-observed (arms hidden).
   The other arm holds its last reference; the pushing arm keeps holding the leaf.
   Every push is measured, and under ``--loop closed`` revised until the view is clear
   (:mod:`agrilogic.sim.push_loop`, which runs the actions).
   The servos and the contact watch are :class:`agrilogic.sim.robot_servo.RobotServo`.
3. Contacts are read every step: an arm geom against a rigid organ (not the arm's own
   approach target) above ``rigid_force_limit_n``, or any left-right arm contact, is a
   safety event. The arm links always collide with leaves (they brush them aside on the
   way in, as a real arm does): the gate treats leaves as pushable, so the path to a
   pre-contact pose behind a leaf runs through it. (Switching leaf contact on only for
   the straight segment is not physical: the gripper already overlaps the leaf there
   and the solver ejects the leaf.)

Reached = the TCP site (the gate's TCP) is within ``reach_tolerance_m`` of the gate's
goal pose position after ``settle_s``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from agrilogic.errors import InputError
from agrilogic.plan import Plan
from agrilogic.scene import Scene
from agrilogic.sim.access import CLOSED_RULE, SUCCESS_RULE, push_succeeded
from agrilogic.sim.bundle import SimScene
from agrilogic.sim.executable import executable_reasons, look_scene, points_b, visible_fraction
from agrilogic.sim.outcome import ExecConfig, Outcome
from agrilogic.sim.plan_screen import PlanScreen
from agrilogic.sim.push_loop import LoopConfig, run_actions
from agrilogic.sim.robot_mjcf import RobotMJCF, build_robot_mjcf, urdf_text_for
from agrilogic.sim.robot_servo import SIDES, RobotServo
from motion.errors import MotionDependencyError, RobotModelError
from motion.feasibility import FeasibilityGate
from motion.gate_config import MotionGateConfig

__all__ = ["Arms", "PlanScreen", "execute_robot_plan", "load_arms"]  # PlanScreen: agrilogic/sim/plan_screen.py


@dataclass(frozen=True)
class Arms:
    """The robot for a trial: the gate that screens plans and its MuJoCo body tree."""

    gate: FeasibilityGate
    mjcf: RobotMJCF

    @property
    def label(self) -> str:
        return f"{self.gate.robot.name} ({self.gate.robot.source})"


def load_arms(robot: str | Path | None = None, seed: int = 0, config: MotionGateConfig | None = None) -> Arms:
    """Resolve the robot like ``agrilogic motion --robot`` and convert it for MuJoCo;
    ``config``: the gate's settings, its ``robot`` postures included (default: MotionGateConfig()).

    Raises:
        InputError: the model is missing, unreadable, not RB-Y1-like, or MuJoCo cannot
            compile it; or the motion extra (pinocchio, ompl) is not installed.
    """
    try:
        gate = FeasibilityGate.create(robot=robot, seed=seed, config=config)
    except RobotModelError as exc:
        raise InputError(exc.source, exc.problem) from None
    except MotionDependencyError as exc:
        raise InputError("--arms robot", exc.one_line()) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"--robot {robot}", f"cannot read the robot model ({exc})") from None
    src = gate.robot.source
    return Arms(gate, build_robot_mjcf(urdf_text_for(src), src, gate.robot.config))


def _abort(reasons: list[str], code: str, label: str, **extra: Any) -> Outcome:
    return Outcome("abort", False, False, True, tuple(reasons), (), (), 0.0, None, None,
                   mode="robot", abort_code=code, robot=label, **extra)


def execute_robot_plan(sim: SimScene, plan: Plan, gate: PlanScreen,
                       config: ExecConfig | None = None,
                       on_executor: Callable[[RobotServo], None] | None = None,
                       scene_dir: str | Path | None = None, loop: LoopConfig | None = None,
                       scene: Scene | None = None) -> Outcome:
    """Screen ``plan`` with ``gate`` on ``scene`` (the scene its ids refer to; default ``sim``'s
    ground truth) and execute it with the robot."""
    config = config or ExecConfig()
    scene = look_scene(sim.graph) if scene is None else scene
    label = f"{gate.robot.name} ({gate.robot.source})"
    reasons = executable_reasons(plan, config, points_b(scene), reach=False)
    if reasons:
        return _abort([r.message for r in reasons], "invalid_plan", label)
    report = gate.screen_plan(plan, scene, scene_dir=scene_dir)
    errors = [v for v in report.violations if v.is_error]
    if errors:
        return _abort([f"infeasible: {v.code}: {v.message}" for v in errors], "infeasible",
                      label, feasibility=tuple(v.code for v in errors),
                      screening_ms=report.total_ms)
    primary = report.primary_side  # the gate may have mirrored the roles (MotionGateConfig.mirror_roles)
    ex = RobotServo(sim, config, primary)
    if on_executor is not None:
        on_executor(ex)
    objs = {o.id: o for o in scene.objects}
    target = plan.target_id
    target_part = objs[target].extras["sim_part"] if target is not None and target in objs else None
    if target_part is not None:
        ex.exempt = {(r.side, int(target_part)) for r in report.actions
                     if r.primitive == "approach" and r.object_id == target}
    for s in SIDES:
        ex.foliage(s, True)
    loop = loop or LoopConfig()
    run = run_actions(sim, ex, gate, report, plan, config, loop, target_part, scene)
    results, access = run.results, run.access
    before = visible_fraction(scene, target_part)
    after = run.pushes[-1].visible_fraction_after if run.pushes else None
    pushed = bool(run.pushes)
    reached = all(r.reached for r in results)
    old = reached and ((not pushed) or (after is not None and after > before
                                        and after >= config.visible_fraction_min))
    gain = reached and (not pushed or push_succeeded(before, after, config.push_gain_min)) \
        and (access is None or access.clear)
    # the closed loop's rule: the approach ran (after a clear look) and reached a clear access
    approach = reached and not run.reasons and any(r.primitive == "approach" for r in results) \
        and (access is None or access.clear)
    success = approach if loop.protocol == "closed" else gain
    risk = bool(ex.events)
    outcome = ("success_with_safety_risk" if risk else "success_safe") if success else "failure"
    return Outcome(outcome, success, risk, False, (), tuple(results), tuple(ex.events),
                   float(ex.data.time), before, after, mode="robot",
                   success_rule=CLOSED_RULE if loop.protocol == "closed" else SUCCESS_RULE,
                   success_visible_fraction_rule=old, access=access,
                   success_push_gain_rule=gain, success_approach_access_rule=approach,
                   pushes=tuple(p.to_json() for p in run.pushes), loop=run.loop_json(loop),
                   loop_reasons=tuple(run.reasons), executed_actions=tuple(run.executed),
                   frames=tuple(ex.frames), robot=label, screening_ms=report.total_ms,
                   arm_sides=tuple(sorted(report.sides.items())), mirrored=report.mirrored)
