"""Feasibility screening of a trial's plans: the robot's motion gate or the proxy arms' reach
check, memoised per plan, with the time it took."""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from typing import Any

from agrilogic.errors import AgrilogicError
from agrilogic.plan import Plan
from agrilogic.scene import Scene
from agrilogic.sim.executable import executable_reasons, points_b
from agrilogic.sim.outcome import ExecConfig
from agrilogic.violation import Violation


# ---------------------------------------------------------------------------------------------
# Feasibility screening (robot gate or proxy reach check), memoised per plan
# ---------------------------------------------------------------------------------------------
class Screening:
    """The motion layer's screening for one trial's scene; each plan is screened once.

    ``callback`` is the planners' ``(plan, scene) -> violations``; with the robot, the object
    also stands in for the gate in :func:`agrilogic.sim.execute.execute_plan`, so the execution
    reuses the verdict the planner got instead of screening again.
    """

    def __init__(self, gate: Any | None, scene: Mapping[str, Any], config: ExecConfig | None = None) -> None:
        self.gate = gate
        self.scene = scene
        self.exec_config = config or ExecConfig()  # its rules: the ones the plans are verified with
        self.seconds = 0.0
        self.calls = 0
        self._reports: dict[str, Any] = {}

    # the FeasibilityGate interface execute_robot_plan uses
    @property
    def robot(self) -> Any:
        return self.gate.robot  # type: ignore[union-attr]

    @property
    def config(self) -> Any:
        return self.gate.config  # type: ignore[union-attr]

    def screen(self, plan: Mapping[str, Any], scene: Mapping[str, Any] | None = None,
               scene_dir: Any = None, **_: Any) -> Any:
        key = json.dumps(plan, sort_keys=True, default=str)
        if key not in self._reports:
            t0 = time.perf_counter()
            try:
                self._reports[key] = self.gate.screen(plan, scene or self.scene)  # type: ignore[union-attr]
            finally:
                self.seconds += time.perf_counter() - t0
                self.calls += 1
        return self._reports[key]

    def violations(self, plan: Mapping[str, Any]) -> tuple[Violation, ...]:
        """The feasibility violations of ``plan`` (errors and warnings)."""
        if self.gate is None:
            return self._proxy(plan)
        try:
            return tuple(self.screen(plan).violations)
        except AgrilogicError as exc:
            code = "bad_depth" if "depth" in type(exc).__name__.lower() else "bad_camera"
            return (Violation("feasibility", "error", code, f"the scene cannot be screened: {exc.one_line()}",
                              rule="motion/feasibility.py:screen"),)

    def callback(self, plan: Plan, scene: Scene) -> tuple[Violation, ...]:
        return self.violations(plan.to_json())  # memoised by the plan JSON the trial record logs

    def _proxy(self, plan: Mapping[str, Any]) -> tuple[Violation, ...]:
        """The kinematic proxy's executability check: every object placed and within reach."""
        if not plan.get("actions"):
            return ()
        key = json.dumps(plan, sort_keys=True, default=str)
        if key not in self._reports:
            t0 = time.perf_counter()
            try:
                self._reports[key] = executable_reasons(dict(plan), self.exec_config,
                                                        points_b(dict(self.scene)))
            finally:
                self.seconds += time.perf_counter() - t0
                self.calls += 1
        reasons = self._reports[key]
        out = []
        for text in reasons:
            step = None
            head = text.split(":", 1)[0]
            if head.startswith("action "):
                try:
                    step = int(head.split()[1]) + 1
                except ValueError:
                    step = None
            code = "out_of_reach" if "reach" in text else "not_executable"
            out.append(Violation("feasibility", "error", code, text,
                                 rule="agrilogic/sim/executable.py:executable_reasons", step=step))
        return tuple(out)

    def steps(self, plan: Mapping[str, Any]) -> list[dict[str, Any]]:
        """Per action: feasible, and (robot) IK / collision / path verdicts read off the codes."""
        found = [v for v in self.violations(plan) if v.is_error]
        out = []
        for k, a in enumerate(plan.get("actions") or []):
            mine = [v for v in found if v.step == k + 1]
            codes = {v.code for v in mine}
            robot = self.gate is not None
            out.append({
                "index": k, "primitive": str(a.get("primitive")),
                "object_id": int(a["object_id"]) if isinstance(a.get("object_id"), int) else -1,
                "feasible": not mine,
                "ik_ok": (not codes & {"ik_unreachable", "joint_limits"}) if robot else None,
                "collision_free": (not any(c.startswith("collision") or c == "self_collision" for c in codes)
                                   if robot else None),
                "path_found": ("no_path" not in codes) if robot else None,
                "reason": "; ".join(v.message for v in mine) or None,
            })
        return out
