"""The ``execution`` block of a campaign record (a line of ``trials.jsonl``) as typed dictionaries.

Split from :mod:`agrilogic.eval.records.trial_json`, which re-exports every name here. The writer
is :mod:`agrilogic.eval.trial.execution`; the simulator's own JSON blocks (``pushes``, ``loop``,
``access``, ``no_push``: ``agrilogic/sim/push_loop.py``, ``agrilogic/sim/access.py``,
``agrilogic/eval/trial/counterfactual.py``) are typed here as those producers write them.
"""

from __future__ import annotations

from typing import Literal, NotRequired, TypedDict

from agrilogic.plan import PlanJson


class SafetyEventJson(TypedDict):
    t_s: float
    kind: str
    detail: NotRequired[str]


class PushJson(TypedDict, total=False):
    """One executed push as measured in MuJoCo (``agrilogic/sim/push_loop.py``, ``PushRecord.to_json``)."""

    index: int
    object_id: int
    direction: str
    orientation: str
    contact_occluder: bool
    occluder_displacement_m: float | None
    tool_front_of_occluder_m: float | None
    visible_fraction_before: float | None
    visible_fraction_after: float | None
    access_rays_total: int
    access_rays_blocked_before: int | None
    access_rays_blocked_after: int | None
    clear_after: bool


class RevisionJson(TypedDict, total=False):
    """One look of the closed loop (``agrilogic/sim/push_loop.py``)."""

    after_push: int
    verdict: str
    violations: list[str]
    reason: str | None


class LoopJson(TypedDict, total=False):
    """``execution.loop``: the closed loop's protocol, looks and revisions (``LoopResult.loop_json``)."""

    protocol: str
    max_pushes: int
    observations: int
    revisions: list[RevisionJson]
    extra_time_s: float
    end: str
    at_max_pushes: str  # written when not "stop"
    approached_uncleared: bool
    withdrawn: list[str]
    aim: str  # written when not "none" (agrilogic/sim/aim.py)
    aims: list[AimJson]


class AimJson(TypedDict, total=False):
    """One look after an approach under ``--aim access`` (``Aim.to_json``, agrilogic/sim/aim.py)."""

    at: str  # after_approach
    before: str | None
    blocked_before: int  # leaf-blocked access rays from the approach's pose (after: at its arrival)
    blocked: list[list[object]]  # [orientation, leaf-blocked rays, rigid-blocked rays]
    screened: list[str]
    chosen: str | None
    side: str | None
    reason: str | None
    screening_ms: float


class AccessJson(TypedDict, total=False):
    """An access-ray test (``agrilogic/sim/access.py``, ``AccessCheck.to_json``)."""

    rays: int
    leaf_blocked: int
    rigid_blocked: int
    clear: bool


class NoPushJson(TypedDict):
    """``execution.no_push``: the approach alone in a copy of the scene (``eval/trial/counterfactual.py``)."""

    plan: PlanJson | None
    executed: bool
    success: bool
    outcome: NotRequired[str]
    safety_risk: NotRequired[bool]
    abort_reason: NotRequired[str | None]
    reasons: NotRequired[list[str]]
    exec_time_s: NotRequired[float | None]
    access: NotRequired[AccessJson | None]
    reached: NotRequired[bool | None]


class ExecActionJson(TypedDict):
    """One executed primitive (``agrilogic/sim/outcome.py`` ``ActionResult``; ``error_m`` [m])."""

    index: int
    primitive: str
    arm: str
    side: str | None
    object_id: int
    reached: bool
    error_m: float
    orientation: str | None
    push_direction: str | None


class OutcomeJson(TypedDict, total=False):
    """What the simulator says of a plan it ran (``agrilogic/sim/outcome.py`` ``Outcome``): the
    first keys of an executed plan's ``execution`` block (:func:`agrilogic.eval.trial.execution.executed`)."""

    outcome: str
    mode: str
    visible_fraction_before: float | None
    visible_fraction_after: float | None
    arm_sides: dict[str, str]
    mirrored: bool
    success_rule: str
    success_visible_fraction_rule: bool | None
    access: AccessJson | None
    success_push_gain_rule: bool | None
    success_approach_access_rule: bool | None
    pushes: list[PushJson]
    loop: LoopJson | None
    actions: list[ExecActionJson]


class RanJson(TypedDict, total=False):
    """What the closed loop adds to an executed plan's block, after :class:`OutcomeJson`."""

    reasons: list[str]  # why the gate refused the plan, or why the closed loop stopped
    plan_executed: PlanJson  # the closed loop revised the plan: what ran


class BlockJson(TypedDict):
    """The keys every ``execution`` block has (:func:`agrilogic.eval.trial.execution.not_executed`),
    with what was achieved (``effect``), ``skipped`` (``--no-execute``) and the no-push counterfactual."""

    executed: bool
    success: bool
    abort_reason: Literal["invalid_plan", "infeasible"] | None
    exec_time_s: float | None
    effect: NotRequired[str | None]
    safety_events: list[SafetyEventJson]
    skipped: NotRequired[bool]
    no_push: NotRequired[NoPushJson]


class ExecutionJson(OutcomeJson, RanJson, BlockJson):
    """``execution``: :class:`BlockJson`, and for a plan that ran :class:`OutcomeJson` and
    :class:`RanJson` before it (:func:`agrilogic.eval.trial.execution.executed`)."""
