"""What an execution is configured with and what it returns (Section 4.2, Table 4).

Outcomes: success = every action reached its goal within ``reach_tolerance_m`` and, for a
cooperative plan, the target's visible fraction after the push (re-observed, arms hidden) is
at least ``visible_fraction_min`` and higher than before (the robot: the access rule of
:mod:`agrilogic.sim.access`); safety risk = a contact above ``rigid_force_limit_n`` between
an arm and a rigid organ other than its own target, or any arm-arm contact; abort = the plan
could not be started (reasons recorded). Time is simulated seconds.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from agrilogic.plan import Action
from agrilogic.sim.access import CLOSED_RULE, SUCCESS_RULE, AccessCheck, push_succeeded
from agrilogic.solver.ruleset import RuleSet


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
    # The rules the plan was verified with (a campaign's --rules / -c), asked which push acts on its
    # target and what a push without a displacement moves; None = the packaged rules.
    rules: RuleSet | None = field(default=None, compare=False, repr=False)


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
    orientation: str | None = None  # robot: the tool orientation the gate kept (motion/tilt.py)
    push_direction: str | None = None  # robot push: the direction the gate kept (clearing.py)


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
    access: AccessCheck | None = None  # robot: the access check of the approach on a fruit target
    success_push_gain_rule: bool | None = None  # robot: the "access" rule's verdict (push gain)
    success_approach_access_rule: bool | None = None  # robot: the "approach_access" rule's verdict
    pushes: tuple[dict[str, object], ...] = ()  # robot: one record per executed push (push_loop.py)
    loop: dict[str, object] | None = None  # robot: the protocol, looks and revisions (push_loop.py)
    loop_reasons: tuple[str, ...] = ()  # robot, closed loop: why it stopped before the approach
    executed_actions: tuple[Action, ...] = ()  # robot: the plan actions that ran, in order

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
            "success_push_gain_rule": self.success_push_gain_rule,
            "success_approach_access_rule": self.success_approach_access_rule,
            "pushes": list(self.pushes), "loop": self.loop, "loop_reasons": list(self.loop_reasons),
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


def failure_reasons(outcome: Outcome, config: ExecConfig) -> tuple[str, ...]:
    """Why a trial that ran did not succeed: one clause per failed success criterion, with its
    numbers (the criteria of :mod:`agrilogic.sim.access` for the ``access`` rule, the old
    visible-fraction rule otherwise); empty for a success or an abort (its reasons are its own)."""
    if outcome.success or outcome.aborted:
        return ()
    out = [f"{a.primitive}({a.arm}, {a.object_id}) ended {a.error_m:.3f} m from its goal "
           f"(tolerance {config.reach_tolerance_m:.3f} m)" for a in outcome.actions if not a.reached]
    before, after = outcome.visible_fraction_before, outcome.visible_fraction_after
    pushed = any(a.primitive == "push" for a in outcome.actions)
    out += list(outcome.loop_reasons)  # the closed loop stopped before the approach
    if pushed and (before is None or after is None):
        out.append(f"the target's visible fraction was not measured around the push "
                   f"(before {_fraction(before)}, after {_fraction(after)})")
    elif pushed and outcome.success_rule == CLOSED_RULE:
        pass  # the closed loop judges a push by the access at the approach (below)
    elif pushed and outcome.success_rule == SUCCESS_RULE:
        if not push_succeeded(before, after, config.push_gain_min):
            out.append(f"the push moved the target's visible fraction {_fraction(before)} -> {_fraction(after)}, "
                       f"short of the required +{config.push_gain_min:.2f}")
    elif pushed and before is not None and after is not None \
            and not (after > before and after >= config.visible_fraction_min):
        out.append(f"the push left the target's visible fraction at {after:.2f} (before {before:.2f}); the "
                   f"visible-fraction rule needs a rise to at least {config.visible_fraction_min:.2f}")
    acc = outcome.access
    if acc is not None and not acc.clear:
        out.append("no access ray could be cast from the gripper to the target" if acc.rays == 0 else
                   f"access blocked: {acc.leaf_blocked} of {acc.rays} rays from the gripper to the target "
                   f"hit a leaf first (success needs 0)")
    return tuple(out) or ("no success criterion failed that the outcome records",)


def _fraction(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.2f}"
