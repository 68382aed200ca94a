"""The no-push counterfactual of a cooperative trial: the approach alone, in a copy of the scene.

Every executed plan that pushes also records what its approach would have done without the
pushes: the same plan with its push actions dropped (``cooperation`` false), screened by the
same gate and executed single shot in a copy of the trial's scene (its own ``MjData`` at the
state the scene was observed in, the arms at home; the trial's own scene is not touched). The
results page reads it (agrilogic/eval/results/closed_loop.py): the push was *needed* when the
approach alone failed, and it *made things worse* when the approach alone succeeded and the
trial with the push did not.

The record field is ``record["execution"]["no_push"]`` (absent in records before it and in
trials whose plan has no push)::

    {"plan": <the approach-only plan>, "executed": bool, "success": bool,
     "outcome": str, "safety_risk": bool, "abort_reason": str|null, "reasons": [str], "exec_time_s": float|null,
     "access": {"rays", "leaf_blocked", "rigid_blocked", "clear"}|null, "reached": bool|null}
"""

from __future__ import annotations

import dataclasses
from typing import Any

from agrilogic.eval.trial.motion_check import Screening
from agrilogic.eval.trial.resources import Modules
from agrilogic.plan import Plan
from agrilogic.scene import Scene
from agrilogic.sim.bundle import SimScene
from agrilogic.sim.execute import ExecConfig, execute_plan
from agrilogic.sim.plan_screen import PlanScreen


def no_push_plan(plan: Plan | None) -> Plan | None:
    """``plan`` without its pushes (cooperation false); None when it has no push to drop."""
    if plan is None:
        return None
    kept = tuple(a for a in plan.actions if a.primitive != "push")
    if len(kept) == len(plan.actions) or not kept:
        return None
    return dataclasses.replace(plan, cooperation=False, actions=kept)


def scene_copy(sim: SimScene) -> SimScene:
    """A copy of the live scene ``sim`` that shares its compiled model and renderer but has its
    own ``MjData``, at the state the scene was observed in (arms at home)."""
    import mujoco  # optional (the sim extra): only a trial that rendered a scene gets here

    model = sim.compiled.model
    data = mujoco.MjData(model)
    robot = getattr(sim.compiled, "robot", None)
    if robot is not None and sim.compiled.arms == "robot":
        robot.apply_home(model, data)
    mujoco.mj_forward(model, data)
    return dataclasses.replace(sim, data=data)


def no_push_counterfactual(sim: SimScene, plan: Plan | None, scene: Scene,
                           gate: PlanScreen | None, config: ExecConfig) -> dict[str, object] | None:
    """The approach alone of ``plan`` in a copy of ``sim`` (see the module docstring), on ``scene``
    (the scene the plan's ids refer to); None when ``plan`` has no push. ``gate``: what screens
    robot plans (None: the proxy arms)."""
    alone = no_push_plan(plan)
    if alone is None:
        return None
    outcome = execute_plan(scene_copy(sim), alone, config, gate=gate, scene=scene)
    reached = None if not outcome.actions else all(a.reached for a in outcome.actions)
    return {"plan": alone.to_json(), "executed": not outcome.aborted, "success": bool(outcome.success),
            "outcome": outcome.outcome, "safety_risk": bool(outcome.safety_risk),
            "abort_reason": outcome.abort_code if outcome.aborted else None,
            "reasons": list(outcome.abort_reasons),
            "exec_time_s": None if outcome.aborted else round(outcome.time_s, 3),
            "access": None if outcome.access is None else outcome.access.to_json(),
            "reached": reached}


def add_no_push(execution: dict[str, Any], sim: SimScene, plan: Plan | None, scene: Scene,
                screening: Screening | None, config: ExecConfig, modules: Modules) -> dict[str, Any]:
    """``execution`` with ``no_push`` set when ``plan`` pushed and was executed (the trial's
    hook, agrilogic/eval/trial/run.py); ``screening``: the trial's ``Screening`` (its gate
    screens the approach-only plan on the robot; None or gate-less: the proxy arms)."""
    if not execution.get("executed") or no_push_plan(plan) is None:
        return execution
    gate = screening if screening is not None and screening.gate is not None else None
    with modules.timed("no_push"):
        found = no_push_counterfactual(sim, plan, scene, gate, config)
    return {**execution, "no_push": found} if found is not None else execution
