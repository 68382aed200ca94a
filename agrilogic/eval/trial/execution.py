"""A trial record's ``execution`` block, typed (:class:`~agrilogic.eval.records.trial_json.ExecutionJson`).

Two constructors give every block a trial writes: :func:`not_executed` for a plan that did not
run (rejected, infeasible, withheld for a re-observe, or ``--no-execute``), and :func:`executed`
for an accepted, feasible plan run in the simulation (:func:`with_no_push` adds its no-push
counterfactual, agrilogic/eval/trial/counterfactual.py). :func:`reset` puts the scene back to the state it was
observed in before a run or a second view.
"""

from __future__ import annotations

import dataclasses
from typing import Any, cast

from agrilogic.eval.records.execution_json import (
    AccessJson,
    BlockJson,
    ExecutionJson,
    LoopJson,
    OutcomeJson,
    PushJson,
    RanJson,
)
from agrilogic.eval.records.record import AbortReason
from agrilogic.eval.trial.counterfactual import add_no_push
from agrilogic.eval.trial.motion_check import Screening
from agrilogic.eval.trial.resources import Modules
from agrilogic.plan import Plan, PlanJson
from agrilogic.scene import Scene
from agrilogic.sim.bundle import SimScene
from agrilogic.sim.execute import ExecConfig, execute_plan
from agrilogic.sim.outcome import Outcome
from agrilogic.sim.push_loop import LoopConfig


def reset(sim: SimScene) -> None:
    """Back to the state the scene was observed in (fresh MjData, arms at home)."""
    import mujoco  # optional (the sim extra): a trial only resets a scene it has rendered

    model, data = sim.compiled.model, sim.data
    mujoco.mj_resetData(model, data)
    robot = getattr(sim.compiled, "robot", None)
    if robot is not None and sim.compiled.arms == "robot":
        robot.apply_home(model, data)
    mujoco.mj_forward(model, data)


def not_executed(abort_reason: AbortReason | None = None, effect: str | None = None,
                 skipped: bool = False) -> ExecutionJson:
    """The block of a plan that did not run: ``abort_reason`` (None: withheld or skipped), what was
    achieved instead (``effect``), ``skipped`` (``--no-execute``: the plan passed and was not run)."""
    out: ExecutionJson = {"executed": False, "success": False, "abort_reason": abort_reason, "exec_time_s": None,
                          "effect": effect, "safety_events": []}
    if skipped:
        out["skipped"] = True
    return out


def executed(sim: SimScene, plan: Plan, scene: Scene, screening: Screening | None, config: ExecConfig,
             real_ids: set[int], modules: Modules, loop: LoopConfig | None = None,
             written: PlanJson | None = None) -> ExecutionJson:
    """Run an accepted, feasible plan in the simulation; the executor acts on ``scene``, the
    perceived scene the plan's ids refer to (the simulation's own ground truth is not touched).
    ``written``: the plan as the record keeps it (``plan_executed`` keeps its keys)."""
    if plan.task == "idle" or not plan.actions:
        return {"executed": True, "success": True, "abort_reason": None, "exec_time_s": 0.0,
                "effect": "idle: nothing to execute", "safety_events": [], "outcome": "success_safe"}
    reset(sim)
    gate = screening if (screening is not None and screening.gate is not None) else None
    with modules.timed("execute"):
        outcome = execute_plan(sim, plan, config, gate=gate, loop=loop, scene=scene)
    return _ran(outcome, plan, real_ids, written)


def with_no_push(execution: ExecutionJson, sim: SimScene, plan: Plan, scene: Scene, screening: Screening | None,
                 config: ExecConfig, modules: Modules) -> ExecutionJson:
    """``execution`` with its no-push counterfactual (the approach alone, in a copy of the scene:
    :func:`agrilogic.eval.trial.counterfactual.add_no_push`) when ``plan`` pushed and was executed."""
    # add_no_push reads and writes the block as a plain dict: its annotations are the boundary
    found = add_no_push(cast("dict[str, Any]", execution), sim, plan, scene, screening, config, modules)
    return cast("ExecutionJson", found)


def _ran(outcome: Outcome, plan: Plan, real_ids: set[int], written: PlanJson | None) -> ExecutionJson:
    """The block of a plan the simulation ran (or its gate refused: the physical layer's refusal)."""
    # the simulator's own JSON (agrilogic/sim/access.py, agrilogic/sim/push_loop.py) is typed as
    # dict[str, object] there; AccessJson, PushJson and LoopJson say what it holds
    head: OutcomeJson = {
        "outcome": outcome.outcome, "mode": outcome.mode,
        "visible_fraction_before": outcome.visible_fraction_before,
        "visible_fraction_after": outcome.visible_fraction_after,
        "arm_sides": dict(outcome.arm_sides), "mirrored": outcome.mirrored,
        # agrilogic/sim/access.py; records without it used "visible_fraction"
        "success_rule": outcome.success_rule,
        "success_visible_fraction_rule": outcome.success_visible_fraction_rule,
        "access": None if outcome.access is None else cast("AccessJson", outcome.access.to_json()),
        # agrilogic/sim/push_loop.py: every push measured, the loop's looks and revisions
        "success_push_gain_rule": outcome.success_push_gain_rule,
        "success_approach_access_rule": outcome.success_approach_access_rule,
        "pushes": cast("list[PushJson]", list(outcome.pushes)), "loop": cast("LoopJson | None", outcome.loop),
        "actions": [{"index": a.index, "primitive": a.primitive, "arm": a.arm, "side": a.side,
                     "object_id": a.object_id, "reached": a.reached, "error_m": round(a.error_m, 4),
                     "orientation": a.orientation, "push_direction": a.push_direction} for a in outcome.actions]}
    ran: RanJson = {}
    if outcome.aborted:  # the validity gate passed, so this is the physical layer's refusal
        out: ExecutionJson = {**head, **ran, **not_executed("infeasible")}
        out["reasons"] = list(outcome.abort_reasons)  # after the five keys, as the records have it
        return out
    if outcome.loop_reasons:  # the closed loop stopped before the approach
        ran["reasons"] = list(outcome.loop_reasons)
    if outcome.loop is not None and outcome.loop.get("revisions"):
        actions = dataclasses.replace(plan, actions=outcome.executed_actions).to_json()["actions"]
        ran["plan_executed"] = {**(written or plan.to_json()), "actions": actions}
    target = plan.target_id
    real = target is None or target in real_ids
    block: BlockJson = {
        "executed": True, "success": bool(outcome.success and real), "abort_reason": None,
        "exec_time_s": round(outcome.time_s, 3), "effect": _effect(outcome, target, real),
        "safety_events": [{"t_s": round(max(0.0, e.time_s), 3), "kind": e.kind,
                           "detail": f"{e.arm} arm{' ' + e.link if e.link else ''} on part {e.part_id}: "
                                     f"{e.force_n:.2f} N"} for e in outcome.events]}
    return {**head, **ran, **block}


def _effect(outcome: Outcome, target: int | None, real: bool) -> str:
    """What the execution achieved, in one line."""
    if not real:
        return f"approached object {target}, which does not exist (a false detection)"
    if outcome.visible_fraction_after is not None:
        return (f"occluder pushed: target visible {outcome.visible_fraction_before:.2f} -> "
                f"{outcome.visible_fraction_after:.2f}" + ("" if outcome.success else " (not cleared)"))
    if outcome.loop_reasons:
        return outcome.loop_reasons[0]
    return "access pose reached" if outcome.success else "access pose missed"


__all__ = ["executed", "not_executed", "reset", "with_no_push"]
