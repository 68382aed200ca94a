"""Physical execution of approach/push plans in the simulated greenhouse.

Two kinds of arms (``ExecConfig``/``sim run --arms``):

* ``robot`` (default, :mod:`agrilogic.sim.robot_exec`): the motion layer's robot model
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

Outcomes (Section 4.2, Table 4): success = every action reached its goal within
``reach_tolerance_m`` and, for a cooperative plan, the target's visible fraction after
the push (re-observed, arms hidden) is at least ``visible_fraction_min`` and higher
than before; safety risk = a contact above ``rigid_force_limit_n`` between an arm and a
rigid organ other than its own target, or any arm-arm contact; abort = the plan could
not be started (reasons recorded). Time is simulated seconds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agrilogic.errors import InputError
from agrilogic.sim.bundle import SimScene
from agrilogic.sim.ground_truth import graph_block, graph_records
from agrilogic.sim.mjcf import TOOL_HOME_B
from motion.primitives import displaced_point, push_direction

ARMS = ("primary", "secondary")
# The robot's shoulder height (embedded model, torso upright) for the proxy's reach sphere.
SHOULDER_B = {"primary": np.array([0.0, -0.22, 1.37]), "secondary": np.array([0.0, 0.22, 1.37])}


@dataclass(frozen=True)
class ExecConfig:
    """Execution parameters; lengths in metres, speeds in m/s, forces in newtons."""

    approach_offset_m: float = 0.10  # Δ_app, Eq. (26) (proxy; the robot uses the gate's)
    precontact_m: float = 0.03  # (proxy; the robot uses the gate's)
    transit_speed_m_s: float = 0.30  # proxy tip speed on transit legs
    contact_speed_m_s: float = 0.10  # tip / TCP speed on the push's contact segment
    joint_speed_rad_s: float = 1.0  # robot: peak joint speed of every tracked motion
    joint_accel_rad_s2: float = 3.0  # robot: peak joint acceleration
    settle_s: float = 0.25
    rest_speed_rad_s: float = 0.05  # re-observe once every leaf swings slower than this ...
    rest_timeout_s: float = 3.0  # ... for 0.1 s, or after this long
    reach_tolerance_m: float = 0.02
    reach_radius_m: float = 0.95  # proxy only: reach sphere around each shoulder
    rigid_force_limit_n: float = 2.0
    visible_fraction_min: float = 0.5  # the old success rule (visible_fraction) only
    push_gain_min: float = 0.10  # access rule: a push raises the visible fraction this much
    frame_every_s: float = 0.0  # > 0: record overview frames for a GIF


@dataclass(frozen=True)
class SafetyEvent:
    """A contact that makes the trial unsafe."""

    time_s: float
    kind: str  # rigid_contact | arm_arm
    arm: str
    part_id: int
    force_n: float
    link: str = ""  # robot: the arm link (body) in contact
    penetration_m: float = 0.0  # how deep the geoms overlapped when first seen


@dataclass(frozen=True)
class ActionResult:
    """What one primitive did."""

    index: int
    primitive: str
    arm: str
    object_id: int
    goal_b: tuple[float, float, float]
    reached: bool
    error_m: float
    end_time_s: float
    rotation_error_rad: float | None = None  # robot: TCP orientation error at the goal
    max_joint_error_rad: float | None = None  # robot: largest servo lag while tracking
    line_deviation_m: float | None = None  # robot push: TCP's largest distance off the line
    side: str | None = None  # robot: the physical arm (right/left) that did it


@dataclass(frozen=True)
class Outcome:
    """The trial's result; ``outcome`` is success_safe | success_with_safety_risk |
    failure | abort."""

    outcome: str
    success: bool
    safety_risk: bool
    aborted: bool
    abort_reasons: tuple[str, ...]
    actions: tuple[ActionResult, ...]
    events: tuple[SafetyEvent, ...]
    time_s: float
    visible_fraction_before: float | None
    visible_fraction_after: float | None
    mode: str = "kinematic_proxy"  # or "robot"
    frames: tuple[np.ndarray, ...] = field(default=(), repr=False, compare=False)
    abort_code: str | None = None  # invalid_plan | infeasible
    robot: str | None = None  # robot: model name and where it came from
    feasibility: tuple[str, ...] = ()  # robot: the gate's violation codes (errors)
    screening_ms: float | None = None  # robot: the gate's wall time for the plan
    arm_sides: tuple[tuple[str, str], ...] = ()  # robot: (plan arm, physical side) pairs
    mirrored: bool = False  # robot: the gate swapped the primary/secondary roles
    success_rule: str = "visible_fraction"  # robot: "access" (agrilogic/sim/access.py)
    success_visible_fraction_rule: bool | None = None  # robot: the old rule's verdict
    access: Any = None  # robot: the AccessCheck of the approach on a fruit target

    def to_json(self) -> dict[str, object]:
        def r(x: float | None, n: int) -> float | None:
            return None if x is None else round(x, n)

        return {
            "outcome": self.outcome, "success": self.success, "safety_risk": self.safety_risk,
            "aborted": self.aborted, "abort_code": self.abort_code,
            "abort_reasons": list(self.abort_reasons),
            "time_s": round(self.time_s, 3), "mode": self.mode, "robot": self.robot,
            "feasibility": list(self.feasibility), "screening_ms": r(self.screening_ms, 1),
            "arm_sides": dict(self.arm_sides), "mirrored": self.mirrored,
            "success_rule": self.success_rule,
            "success_visible_fraction_rule": self.success_visible_fraction_rule,
            "access": None if self.access is None else self.access.to_json(),
            "visible_fraction_before": self.visible_fraction_before,
            "visible_fraction_after": self.visible_fraction_after,
            "actions": [{**a.__dict__, "goal_b": [round(x, 4) for x in a.goal_b],
                         "error_m": round(a.error_m, 4), "end_time_s": round(a.end_time_s, 3),
                         "rotation_error_rad": r(a.rotation_error_rad, 4),
                         "max_joint_error_rad": r(a.max_joint_error_rad, 4),
                         "line_deviation_m": r(a.line_deviation_m, 4)}
                        for a in self.actions],
            "events": [{**e.__dict__, "time_s": round(e.time_s, 3),
                        "force_n": round(e.force_n, 3),
                        "penetration_m": round(e.penetration_m, 5)} for e in self.events],
        }


def _points_b(scene: dict[str, object]) -> dict[int, np.ndarray]:
    """Object centres in the base frame, Eq. (25): p^B = T_BC p^C."""
    t = np.asarray(graph_block(scene, "camera")["T_base_camera"], dtype=float)
    return {int(o["id"]): t[:3, :3] @ np.asarray(o["center_3d"], float) + t[:3, 3]
            for o in graph_records(scene, "objects")}


class Executor:
    """Runs primitives on a live :class:`SimScene` (the scene's data advances)."""

    def __init__(self, sim: SimScene, config: ExecConfig = ExecConfig()) -> None:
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


def _validate(plan: dict[str, object], scene: dict[str, object], cfg: ExecConfig,
              pts: dict[int, np.ndarray], reach: bool = True) -> list[str]:
    reasons = []
    actions = plan.get("actions")
    if not isinstance(actions, list) or not actions:
        return ["plan has no actions to execute"]
    target = plan.get("target_id")
    for n, a in enumerate(actions):
        if not isinstance(a, dict):
            reasons.append(f"action {n}: not an object")
            continue
        prim, arm, oid = a.get("primitive"), a.get("arm"), a.get("object_id")
        if prim not in ("approach", "push"):
            reasons.append(f"action {n}: unknown primitive {prim!r}")
        if arm not in ARMS:
            reasons.append(f"action {n}: unknown arm {arm!r}")
        if not isinstance(oid, int) or oid not in pts:
            reasons.append(f"action {n}: object {oid!r} is not in the scene")
            continue
        if prim == "push" and (not isinstance(target, int) or target not in pts or target == oid):
            reasons.append(f"action {n}: push needs a target_id other than the occluder")
        if reach and arm in ARMS and np.linalg.norm(pts[oid] - SHOULDER_B[arm]) > cfg.reach_radius_m:
            reasons.append(f"action {n}: object {oid} is out of the {arm} arm's reach")
    return reasons


def leaf_dofs(model: object) -> np.ndarray:
    """Velocity indices of every leaf's ball joint."""
    import mujoco

    m: Any = model
    out: list[int] = []
    for j in range(m.njnt):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or ""
        if name.startswith("leafjoint"):
            out.extend(range(int(m.jnt_dofadr[j]), int(m.jnt_dofadr[j]) + 3))
    return np.asarray(out, dtype=int)


def wait_for_rest(step: Callable[[], None], data: object, dofs: np.ndarray,
                  cfg: ExecConfig) -> None:
    """Step until every leaf turns slower than ``rest_speed_rad_s`` for 0.1 s (or
    ``rest_timeout_s`` passes), so a re-observation does not catch a leaf mid-swing."""
    d: Any = data
    start, calm_since = float(d.time), float(d.time)
    while float(d.time) - start < cfg.rest_timeout_s:
        if dofs.size and float(np.max(np.abs(d.qvel[dofs]))) >= cfg.rest_speed_rad_s:
            calm_since = float(d.time)
        elif float(d.time) - calm_since >= 0.1:
            return
        step()


def _visible(graph: dict[str, object], part: int | None) -> float:
    for o in graph_records(graph, "objects"):
        if o["sim_part"] == part:
            return float(o["visible_fraction"])
    return 0.0


def execute_plan(sim: SimScene, plan: dict[str, object], config: ExecConfig = ExecConfig(),
                 on_executor: Callable[[object], None] | None = None,
                 gate: object | None = None) -> Outcome:
    """Execute ``plan`` (the core plan JSON) in ``sim``; see the module docstring.

    ``sim`` decides the arms: a scene compiled with ``arms="robot"`` needs ``gate`` (a
    ``motion.feasibility.FeasibilityGate`` for the same robot model); the proxy ignores it.
    """
    if sim.compiled.arms == "robot":
        from agrilogic.sim.robot_exec import execute_robot_plan

        if gate is None:
            raise InputError("execute", "robot arms need the feasibility gate of their model")
        return execute_robot_plan(sim, plan, gate, config, on_executor)  # type: ignore[arg-type]
    scene = sim.graph
    pts = _points_b(scene)
    reasons = _validate(plan, scene, config, pts)
    if reasons:
        return Outcome("abort", False, False, True, tuple(reasons), (), (), 0.0, None, None,
                       abort_code="invalid_plan")
    ex = Executor(sim, config)
    if on_executor is not None:
        on_executor(ex)
    objs = {int(o["id"]): o for o in graph_records(scene, "objects")}
    target = plan.get("target_id")
    target_part = objs[target]["sim_part"] if isinstance(target, int) and target in objs else None
    ex._exempt = {int(target_part)} if target_part is not None else set()
    z_b = np.asarray(graph_block(scene, "camera")["T_base_camera"])[:3, 2]
    before = _visible(scene, target_part)
    after: float | None = None
    results = []
    pushed = False
    actions = plan["actions"]
    if not isinstance(actions, list):  # unreachable: _validate rejects such plans
        raise InputError("plan", "plan has no actions to execute")
    for n, a in enumerate(actions):
        arm, oid = str(a["arm"]), int(a["object_id"])
        if a["primitive"] == "approach":
            goal = pts[oid] - config.approach_offset_m * z_b  # Eq. (26)
            err = ex.move(arm, goal, config.transit_speed_m_s, foliage=False)
        else:
            alpha = float(a.get("displacement", 0.08))
            if alpha <= 0:
                raise InputError("plan", f"action {n}: displacement must be > 0, got {alpha}")
            if not isinstance(target, int):  # unreachable: _validate rejects such plans
                raise InputError("plan", f"action {n}: push needs a target_id")
            v = push_direction(pts[oid], pts[int(target)])  # Eq. (27)
            goal = displaced_point(pts[oid], v, alpha)  # Eq. (28)
            ex.move(arm, pts[oid] - config.precontact_m * v, config.transit_speed_m_s, False)
            err = ex.move(arm, np.asarray(goal), config.contact_speed_m_s, foliage=True)
            wait_for_rest(ex._step, sim.data, leaf_dofs(sim.compiled.model), config)
            _, graph = sim.reobserve()
            after, pushed = _visible(graph, target_part), True
        gx, gy, gz = (float(x) for x in goal)
        results.append(ActionResult(n, str(a["primitive"]), arm, oid, (gx, gy, gz),
                                    err <= config.reach_tolerance_m, err,
                                    float(sim.data.time)))  # type: ignore[attr-defined]
    reached = all(r.reached for r in results)
    cleared = (not pushed) or (after is not None and after >= config.visible_fraction_min
                               and after > before)
    success, risk = reached and cleared, bool(ex.events)
    label = ("success_with_safety_risk" if risk else "success_safe") if success else "failure"
    return Outcome(label, success, risk, False, (), tuple(results), tuple(ex.events),
                   float(sim.data.time), before, after, frames=tuple(ex.frames))  # type: ignore[attr-defined]
