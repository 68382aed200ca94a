"""The closed loop's settings and records (agrilogic/sim/push_loop.py runs it; docs/sim.md "The closed loop").

:class:`LoopConfig` is what a trial asks of the loop (the protocol, ``--max-pushes``, the reviser,
``--at-max-pushes``, the robot's own look, ``--aim``); :class:`PushRecord` and :class:`LoopResult`
are what it measured, written as ``execution.pushes`` and ``execution.loop``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Protocol

from agrilogic.errors import InputError
from agrilogic.plan import Action, Plan, PlanJson
from agrilogic.scene import Scene
from agrilogic.sim.access import AccessCheck
from agrilogic.sim.aim import Aim
from agrilogic.sim.ground_truth import GroundTruthGraph
from agrilogic.sim.outcome import ActionResult
from agrilogic.sim.render import Observation

PROTOCOLS = ("single", "closed")
# What the closed loop does when it can push no more without a clear view (--max-pushes pushes, or,
# unless ``stop``, no revision the motion gate can screen): stop before the approach (the default:
# approach only when clear), or approach anyway (the gate screened that approach from the arms' joints
# before the last push; the record says ``approached_uncleared``). ``withdraw``: as ``approach``, but
# first the pushing arm retraces its executed joint paths (every segment and leg of its pushes, in
# reverse) back to where it started, so the approaching gripper meets a free leaf rather than one
# pinned by the holding tool (``withdrawn``).
AT_MAX_PUSHES = ("stop", "approach", "withdraw")

# The push geometry a protocol uses when --push-direction is not given: the closed loop ranks the
# candidates by calibrated clearance (issue #26 measured it above ``clearing`` on every seed), the
# single-shot protocol keeps ``clearing`` so the paper-comparison rows stay as they were.
DEFAULT_PUSH_DIRECTION = {"single": "clearing", "closed": "ranked"}
# Three pushes in all (the planned one and two revisions): the gate's best direction, then a
# re-push or a second occluder from the new look; each push and look costs about 2-4 s of
# simulated time, against the paper's 9.8 s cooperative mean.
DEFAULT_MAX_PUSHES = 3
# Under ``aim`` access: the most approaches of the target in a trial, the first included (each
# after a look; agrilogic/sim/aim.py).
APPROACH_ATTEMPTS = 3


# Whether the closed loop looks again after an approach that met a leaf and aims it anew
# (agrilogic/sim/aim.py) when --aim is not given: it does (issue #26: 8 of 9 cooperative failures on
# three embedded seeds reached the target, no trial got worse); the single-shot protocol runs the plan
# as screened.
DEFAULT_AIM = {"single": "none", "closed": "access"}


def aim_for(loop: str, given: str | None, look: str = "simulator") -> str:
    """``--aim`` as given, else the protocol's default (:data:`DEFAULT_AIM`); ``look``: whose look the
    closed loop has, ``simulator`` (``--perception gt``, ``sim run``) or ``robot`` (a perception
    model's, which casts no access rays: the loop does not aim, and ``none`` is the default).

    Raises:
        InputError: ``access`` under the single-shot protocol (it looks only in the closed loop) or
            with the robot's own look.
    """
    if given == "access" and loop != "closed":
        raise InputError("--aim access", "the approach is aimed by the closed loop's look: add --loop closed")
    if given == "access" and look == "robot":
        raise InputError("--aim access", "the aim casts the simulator's access rays, and under a perception "
                         "model the look is the robot's own: use --perception gt, or leave --aim out")
    if look == "robot":
        return "none"
    return given if given is not None else DEFAULT_AIM.get(loop, "none")


def push_direction_for(loop: str, given: str | None) -> str:
    """``--push-direction`` as given, else the protocol's default (:data:`DEFAULT_PUSH_DIRECTION`)."""
    return given if given is not None else DEFAULT_PUSH_DIRECTION.get(loop, "clearing")


@dataclass(frozen=True)
class Revision:
    """A proposed revision: the cumulative plan, clingo's verdict and its error codes."""

    plan: Plan | None
    verified: bool
    violations: tuple[str, ...] = ()
    reason: str | None = None


class Reviser(Protocol):
    """Proposes and verifies a revision from the actions executed so far, the objects whose
    leaves block access rays (most rays first) and the new look's scene."""

    def __call__(self, executed: Sequence[Action], blocking: Sequence[int], scene: Scene) -> Revision: ...


@dataclass(frozen=True)
class Seen:
    """The robot's own look after a push (a :class:`Looker`'s answer): whether the view of the
    target is clear, the objects in its way (the plan's ids, the most in the way first), the scene
    a revision is screened on (the plan's ids; None: the look's ground truth) and what was
    seen (the push record's ``seen``)."""

    clear: bool
    blocking: tuple[int, ...] = ()
    graph: Scene | None = None
    record: Mapping[str, object] = field(default_factory=dict)


class Looker(Protocol):
    """The robot's look at the frame rendered after push ``push`` (0-based), given that frame
    (``obs``) and its ground truth (``graph``): agrilogic/eval/trial/look.py under a perception model."""

    def __call__(self, obs: Observation, graph: GroundTruthGraph, push: int) -> Seen: ...


@dataclass(frozen=True)
class LoopConfig:
    """The protocol (``single`` | ``closed``), the most pushes in all, the reviser, and what
    happens at ``max_pushes`` without a clear view (:data:`AT_MAX_PUSHES`)."""

    protocol: str = "single"
    max_pushes: int = DEFAULT_MAX_PUSHES
    reviser: Reviser | None = field(default=None, compare=False, repr=False)
    at_max_pushes: str = "stop"
    # the robot's own look (a perception model); None: the simulator's access rays decide
    look: Looker | None = field(default=None, compare=False, repr=False)
    # closed loop, after an approach whose gripper met a leaf: ``none`` or ``access`` (back out and
    # approach again with the orientation that sees the target best, agrilogic/sim/aim.py)
    aim: str = "none"


@dataclass(frozen=True)
class PushRecord:
    """What one executed push did (lengths in metres)."""

    index: int
    object_id: int
    side: str
    direction: str | None
    orientation: str | None
    predicted_clearance: float | None
    contact_steps: int  # sim steps with the arm touching the occluder on the straight segment
    contact_path_steps: int  # ... on the path to the pre-contact pose
    contact_peak_n: float  # the largest normal force of those contacts, path and segment [N]
    occluder_displacement_m: float | None
    visible_fraction_before: float | None
    visible_fraction_after: float | None
    access_before: AccessCheck | None
    access_after: AccessCheck | None
    revision: int
    seen: Seen | None = None  # the robot's own look (LoopConfig.look), beside the simulator's measurement
    # how far the straight segment's start (the TCP) lies in front of the occluder's geoms' centre
    # along the camera's optical axis, before the push [m]; > 0: between the camera and the leaf
    tool_front_of_occluder_m: float | None = None

    @property
    def clear_after(self) -> bool:
        """The simulator's verdict: no leaf on an access ray (True where none was cast)."""
        return self.access_after is None or self.access_after.clear

    @property
    def verdict_clear(self) -> bool:
        """What the loop acts on: the robot's own look where it has one, else the simulator's."""
        return self.seen.clear if self.seen is not None else self.clear_after

    def to_json(self) -> dict[str, object]:
        def blocked(a: AccessCheck | None) -> int | None:
            return None if a is None else a.leaf_blocked

        def r(x: float | None) -> float | None:
            return None if x is None else round(float(x), 4)

        out: dict[str, object] = {
                "index": self.index, "object_id": self.object_id, "arm": "secondary", "side": self.side,
                "direction": self.direction, "orientation": self.orientation,
                "predicted_clearance": self.predicted_clearance,
                "contact_occluder": self.contact_steps > 0, "contact_occluder_steps": self.contact_steps,
                "contact_occluder_path": self.contact_path_steps > 0,
                "contact_occluder_peak_n": round(self.contact_peak_n, 4),
                "occluder_displacement_m": r(self.occluder_displacement_m),
                "tool_front_of_occluder_m": r(self.tool_front_of_occluder_m),
                "visible_fraction_before": r(self.visible_fraction_before),
                "visible_fraction_after": r(self.visible_fraction_after),
                "access_rays_total": 0 if self.access_after is None else self.access_after.rays,
                "access_rays_blocked_before": blocked(self.access_before),
                "access_rays_blocked_after": blocked(self.access_after),
                "access_rays_clear_before": None if self.access_before is None else self.access_before.clear,
                "access_rays_clear_after": None if self.access_after is None else self.access_after.clear,
                "clear_after": self.clear_after, "revision": self.revision}
        if self.seen is not None:  # records of looks by the simulator alone keep their fields
            out["seen"] = dict(self.seen.record)
        return out


@dataclass
class LoopResult:
    """The executed actions, the push records, the approach's access check and the loop's log."""

    results: list[ActionResult] = field(default_factory=list)
    pushes: list[PushRecord] = field(default_factory=list)
    access: AccessCheck | None = None
    revisions: list[dict[str, object]] = field(default_factory=list)
    executed: list[Action] = field(default_factory=list)
    observations: int = 0
    extra_time_s: float = 0.0
    end: str = "no_push"
    reasons: list[str] = field(default_factory=list)
    approached_uncleared: bool = False
    withdrawn: tuple[str, ...] = ()  # under ``withdraw``: the arms that retraced their pushes
    aims: list[Aim] = field(default_factory=list)  # under ``aim`` access: each look after an approach

    def loop_json(self, loop: LoopConfig) -> dict[str, object]:
        out: dict[str, object] = {"protocol": loop.protocol, "max_pushes": loop.max_pushes,
               "observations": self.observations, "revisions": list(self.revisions),
               "extra_time_s": round(self.extra_time_s, 3), "end": self.end}
        if loop.at_max_pushes != "stop":  # records from before the option keep their fields
            out.update(at_max_pushes=loop.at_max_pushes, approached_uncleared=self.approached_uncleared)
        if loop.at_max_pushes == "withdraw":
            out["withdrawn"] = list(self.withdrawn)
        if loop.aim != "none":
            out.update(aim=loop.aim, aims=[a.to_json() for a in self.aims])
        if loop.look is not None:  # the robot's own look decided; how often the simulator's agreed
            seen = [p for p in self.pushes if p.seen is not None]
            out.update(look="robot", looks_agreeing_with_simulator=sum(p.seen.clear == p.clear_after
                                                                       for p in seen if p.seen is not None))
        return out



def revision_json(plan: Plan) -> PlanJson:
    """A revision as its record has it: the plan's JSON without ``evidence`` (a revision states none)."""
    out = plan.to_json()
    del out["evidence"]
    return out
