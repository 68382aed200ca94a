"""Feasibility screening of a trial's plans: the robot's motion gate or the proxy arms' reach
check, memoised per plan, with the time it took."""

from __future__ import annotations

import time
from pathlib import Path

from agrilogic.errors import AgrilogicError
from agrilogic.eval.records.trial_json import StepJson
from agrilogic.plan import Plan
from agrilogic.scene import Scene
from agrilogic.sim.executable import executable_reasons, points_b
from agrilogic.sim.outcome import ExecConfig
from agrilogic.violation import Violation
from motion.camera import FloatArray
from motion.feasibility import FeasibilityGate, unscreenable
from motion.gate_config import MotionGateConfig
from motion.report import FeasibilityReport
from motion.robot import RobotModel

#: Where the proxy's refusals come from (its violations' rule).
PROXY_RULE = "agrilogic/sim/executable.py:executable_reasons"


# ---------------------------------------------------------------------------------------------
# Feasibility screening (robot gate or proxy reach check), memoised per plan
# ---------------------------------------------------------------------------------------------
class Screening:
    """The motion layer's screening for one trial's scene; each plan is screened once.

    ``callback`` is the planners' ``(plan, scene) -> violations``; with the robot, the object
    also stands in for the gate in :func:`agrilogic.sim.execute.execute_plan` (a
    :class:`agrilogic.sim.plan_screen.PlanScreen`), so the execution reuses the verdict the
    planner got instead of screening again. The memo is keyed by the plan's value.
    """

    def __init__(self, gate: FeasibilityGate | None, scene: Scene,
                 config: ExecConfig | None = None) -> None:
        self.gate = gate
        self.scene = scene
        self.exec_config = config or ExecConfig()  # its rules: the ones the plans are verified with
        self.seconds = 0.0
        self.calls = 0
        self._reports: dict[Plan, FeasibilityReport] = {}
        self._proxy_memo: dict[Plan, tuple[Violation, ...]] = {}

    # the PlanScreen interface execute_robot_plan uses
    @property
    def robot(self) -> RobotModel:
        return self._gate().robot

    @property
    def config(self) -> MotionGateConfig:
        return self._gate().config

    def _gate(self) -> FeasibilityGate:
        if self.gate is None:
            raise TypeError("the proxy arms' screening has no motion gate")
        return self.gate

    def screen_plan(self, plan: Plan, scene: Scene | None = None, scene_dir: str | Path | None = None,
                    q_start: FloatArray | None = None) -> FeasibilityReport:
        """The gate's report of ``plan`` on ``scene`` (default: the trial's), screened once per plan
        (from the home pose: ``q_start`` is for the gate itself, agrilogic/sim/plan_screen.py)."""
        if plan not in self._reports:
            t0 = time.perf_counter()
            try:
                self._reports[plan] = self._gate().screen_plan(plan, scene or self.scene)
            finally:
                self.seconds += time.perf_counter() - t0
                self.calls += 1
        return self._reports[plan]

    def violations(self, plan: Plan) -> tuple[Violation, ...]:
        """The feasibility violations of ``plan`` (errors and warnings)."""
        if self.gate is None:
            return self._proxy(plan)
        try:
            return tuple(self.screen_plan(plan).violations)
        except AgrilogicError as exc:
            return (unscreenable(exc),)

    def callback(self, plan: Plan, scene: Scene) -> tuple[Violation, ...]:
        return self.violations(plan)  # memoised by the plan's value

    def _proxy(self, plan: Plan) -> tuple[Violation, ...]:
        """The kinematic proxy's executability check: every object placed and within reach."""
        if not plan.actions:
            return ()
        if plan not in self._proxy_memo:
            t0 = time.perf_counter()
            try:
                reasons = executable_reasons(plan, self.exec_config, points_b(self.scene))
                self._proxy_memo[plan] = tuple(
                    Violation("feasibility", "error", "out_of_reach" if r.code == "out_of_reach" else "not_executable",
                              r.message, rule=PROXY_RULE, step=r.step) for r in reasons)
            finally:
                self.seconds += time.perf_counter() - t0
                self.calls += 1
        return self._proxy_memo[plan]

    def steps(self, plan: Plan) -> list[StepJson]:
        """Per action: feasible, and (robot) IK / collision / path verdicts read off the codes."""
        found = [v for v in self.violations(plan) if v.is_error]
        out: list[StepJson] = []
        robot = self.gate is not None
        for k, a in enumerate(plan.actions):
            mine = [v for v in found if v.step == k + 1]
            codes = {v.code for v in mine}
            out.append({
                "index": k, "primitive": a.primitive, "object_id": a.object_id,
                "feasible": not mine,
                "ik_ok": (not codes & {"ik_unreachable", "joint_limits"}) if robot else None,
                "collision_free": (not any(c.startswith("collision") or c == "self_collision" for c in codes)
                                   if robot else None),
                "path_found": ("no_path" not in codes) if robot else None,
                "reason": "; ".join(v.message for v in mine) or None,
            })
        return out
