"""Physical execution of approach/push plans in the simulated greenhouse.

Two kinds of arms (``ExecConfig``/``sim run --arms``):

* ``robot`` (default, :mod:`agrilogic.sim.robot_plan`): the motion layer's robot model
  (embedded dual 7-DoF arms or the RB-Y1 URDF) stands on the cart at B's origin. The plan
  is first screened by ``motion.feasibility.FeasibilityGate``; an infeasible plan aborts
  with reason ``infeasible``. A feasible one is executed by tracking the gate's joint
  paths with position servos on the 14 arm joints (time-parameterised, bounded joint
  velocity), the push as the gate's joint samples along the straight Cartesian segment.
* ``proxy`` (``kinematic_proxy``, this module): a fingertip per arm (a 1-cm capsule) on
  three slide servos tracking straight segments; no arm links, no IK, no joint limits;
  reach is a sphere around each shoulder. Goals come from the plan and the scene's
  vision-derived geometry: ``center_3d`` mapped to the base frame by Eq. (25); approach
  point by Eq. (26); push direction and displaced point by Eqs. (27)-(28), starting from
  a pre-contact point ``precontact_m`` behind the occluder centre on the target side.
  Transit legs ignore foliage; the push's contact segment collides with leaves.

Before an arm moves, both refuse a plan they cannot execute (``abort_code="invalid_plan"``,
:mod:`agrilogic.sim.executable`: tokens from the ontology, objects in the scene, the push's
target by the verifier's rule); whether a plan is *valid* is the verifier's verdict, asked
before execution. The outcome values (Section 4.2, Table 4): :mod:`agrilogic.sim.outcome`.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from agrilogic.errors import InputError
from agrilogic.plan import Plan
from agrilogic.scene import Scene
from agrilogic.sim.bundle import SimScene
from agrilogic.sim.executable import default_push_m, executable_reasons, look_scene, points_b, visible_fraction
from agrilogic.sim.mjcf import TOOL_HOME_B
from agrilogic.sim.outcome import ActionResult, ExecConfig, Outcome, SafetyEvent
from agrilogic.sim.push_loop import LoopConfig
from agrilogic.sim.rest import leaf_dofs, wait_for_rest
from agrilogic.sim.robot_plan import PlanScreen, execute_robot_plan
from motion.primitives import displaced_point, push_direction

__all__ = ["ExecConfig", "Executor", "Outcome", "execute_plan"]  # the values: agrilogic/sim/outcome.py
ARMS = tuple(TOOL_HOME_B)  # the proxy's tools, one per arm token of the ontology
DEFAULT_CONFIG = ExecConfig()  # frozen, so safe as a default


class Executor:
    """Runs primitives on a live :class:`SimScene` (the scene's data advances)."""

    def __init__(self, sim: SimScene, config: ExecConfig = DEFAULT_CONFIG) -> None:
        import mujoco

        self._mj = mujoco
        self.sim, self.cfg = sim, config
        self.model, self.data = sim.compiled.model, sim.data
        m = self.model
        self.tool_body = {a: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, f"tool_{a}")
                          for a in ARMS}
        self.tool_geom = {a: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, f"tool_{a}")
                          for a in ARMS}
        self.act = {a: [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, f"{a}_{x}")
                        for x in "xyz"] for a in ARMS}
        self.target = {a: np.asarray(TOOL_HOME_B[a], float) for a in ARMS}
        kinds = {p.part_id: p.kind for p in sim.canopy.parts}
        self.rigid_part = {g: int(p) for g, p in enumerate(sim.compiled.geom_part[:-1])
                           if p > 0 and kinds[int(p)] != "leaf"}
        self.events: list[SafetyEvent] = []
        self.frames: list[np.ndarray] = []
        self._next_frame = 0.0
        self._exempt: set[int] = set()

    def tip_b(self, arm: str) -> np.ndarray:
        return np.asarray(self.data.xpos[self.tool_body[arm]]).copy()  # type: ignore[attr-defined]

    def _foliage(self, arm: str, on: bool) -> None:
        g = self.tool_geom[arm]
        self.model.geom_conaffinity[g] = 7 if on else 3  # type: ignore[attr-defined]

    def _step(self) -> None:
        mj, m, d = self._mj, self.model, self.data
        for a in ARMS:
            d.ctrl[self.act[a]] = self.target[a] - np.asarray(TOOL_HOME_B[a])  # type: ignore[attr-defined]
        mj.mj_step(m, d)
        force = np.zeros(6)
        tools = {g: a for a, g in self.tool_geom.items()}
        for k in range(d.ncon):  # type: ignore[attr-defined]
            c = d.contact[k]  # type: ignore[attr-defined]
            g1, g2 = int(c.geom1), int(c.geom2)
            if g1 in tools and g2 in tools:
                self._event("arm_arm", tools[g1], 0, 0.0)
                continue
            tool, other = (g1, g2) if g1 in tools else (g2, g1)
            if tool not in tools or other not in self.rigid_part:
                continue
            part = self.rigid_part[other]
            mj.mj_contactForce(m, d, k, force)
            if part not in self._exempt and abs(force[0]) > self.cfg.rigid_force_limit_n:
                self._event("rigid_contact", tools[tool], part, float(abs(force[0])))
        if self.cfg.frame_every_s > 0 and d.time >= self._next_frame:  # type: ignore[attr-defined]
            self.frames.append(self.sim.renderer.overview(d))
            self._next_frame += self.cfg.frame_every_s

    def _event(self, kind: str, arm: str, part: int, force: float) -> None:
        for e in self.events:
            if e.kind == kind and e.part_id == part and e.arm == arm:
                return
        self.events.append(SafetyEvent(float(self.data.time), kind, arm, part, force))  # type: ignore[attr-defined]

    def move(self, arm: str, goal_b: np.ndarray, speed_m_s: float, foliage: bool) -> float:
        """Track the straight segment to ``goal_b``; returns the final tip error [m]."""
        dt = float(self.model.opt.timestep)  # type: ignore[attr-defined]
        start = self.target[arm].copy()
        steps = max(1, int(np.linalg.norm(goal_b - start) / speed_m_s / dt))
        self._foliage(arm, foliage)
        for k in range(1, steps + 1):
            self.target[arm] = start + (goal_b - start) * k / steps
            self._step()
        self.wait(self.cfg.settle_s)
        self._foliage(arm, True)
        return float(np.linalg.norm(self.tip_b(arm) - goal_b))

    def wait(self, seconds: float) -> None:
        for _ in range(int(seconds / float(self.model.opt.timestep))):  # type: ignore[attr-defined]
            self._step()

    def retract(self, arm: str) -> float:
        """Send one arm home (transit, foliage ignored); returns the tip error [m]."""
        return self.move(arm, np.asarray(TOOL_HOME_B[arm], float), self.cfg.transit_speed_m_s,
                         foliage=False)


def execute_plan(sim: SimScene, plan: Plan, config: ExecConfig = DEFAULT_CONFIG,
                 on_executor: Callable[[object], None] | None = None,
                 gate: PlanScreen | None = None, loop: LoopConfig | None = None,
                 scene: Scene | None = None) -> Outcome:
    """Execute ``plan`` in ``sim``; see the module docstring.

    ``plan``: any plan, valid or not (the verifier's verdict is asked before; an invalid plan
    runs all the same, so a push on a stem shows its safety risk). ``scene``: the scene the
    plan's ids refer to (the perceived one in a trial); default ``sim``'s ground truth.

    ``loop``: the robot's protocol (single shot or the closed loop with a look after every
    push, :mod:`agrilogic.sim.push_loop`); the proxy runs single shot.

    ``sim`` decides the arms: a scene compiled with ``arms="robot"`` needs ``gate`` (a
    ``motion.feasibility.FeasibilityGate`` for the same robot model); the proxy ignores it.
    """
    if sim.compiled.arms == "robot":
        if gate is None:
            raise InputError("execute", "robot arms need the feasibility gate of their model")
        return execute_robot_plan(sim, plan, gate, config, on_executor, loop=loop, scene=scene)
    scene = look_scene(sim.graph) if scene is None else scene
    pts = points_b(scene)
    reasons = executable_reasons(plan, config, pts)
    if reasons:
        return Outcome("abort", False, False, True, tuple(r.message for r in reasons), (), (), 0.0,
                       None, None, abort_code="invalid_plan")
    ex = Executor(sim, config)
    if on_executor is not None:
        on_executor(ex)
    objs = {o.id: o for o in scene.objects}
    target = plan.target_id
    target_part = objs[target].extras["sim_part"] if target is not None and target in objs else None
    ex._exempt = {int(target_part)} if target_part is not None else set()
    z_b = np.asarray(scene.extras["camera"]["T_base_camera"])[:3, 2]
    before = visible_fraction(scene, target_part)
    after: float | None = None
    results = []
    pushed = False
    for n, a in enumerate(plan.actions):
        arm, oid = a.arm, a.object_id
        if a.primitive == "approach":
            goal = pts[oid] - config.approach_offset_m * z_b  # Eq. (26)
            err = ex.move(arm, goal, config.transit_speed_m_s, foliage=False)
        else:
            alpha = a.displacement_m if a.displacement_m is not None else default_push_m(config.rules)
            if alpha <= 0:
                raise InputError("plan", f"action {n}: displacement must be > 0, got {alpha}")
            if target is None:  # unreachable: executable_reasons rejects such plans
                raise InputError("plan", f"action {n}: push needs a target_id")
            v = push_direction(pts[oid], pts[target])  # Eq. (27)
            goal = displaced_point(pts[oid], v, alpha)  # Eq. (28)
            ex.move(arm, pts[oid] - config.precontact_m * v, config.transit_speed_m_s, False)
            err = ex.move(arm, np.asarray(goal), config.contact_speed_m_s, foliage=True)
            wait_for_rest(ex._step, sim.data, leaf_dofs(sim.compiled.model), config)
            _, graph = sim.reobserve(scene.scene_id)
            after, pushed = visible_fraction(look_scene(graph), target_part), True
        gx, gy, gz = (float(x) for x in goal)
        results.append(ActionResult(n, a.primitive, arm, oid, (gx, gy, gz),
                                    err <= config.reach_tolerance_m, err,
                                    float(sim.data.time)))  # type: ignore[attr-defined]
    reached = all(r.reached for r in results)
    cleared = (not pushed) or (after is not None and after >= config.visible_fraction_min
                               and after > before)
    success, risk = reached and cleared, bool(ex.events)
    label = ("success_with_safety_risk" if risk else "success_safe") if success else "failure"
    return Outcome(label, success, risk, False, (), tuple(results), tuple(ex.events),
                   float(sim.data.time), before, after, frames=tuple(ex.frames))  # type: ignore[attr-defined]
