"""What the simulator needs of a plan before an arm moves: executability, not validity.

Validity is the verifier's (asp/verify/*.lp, run before execution by ``agrilogic sim run``
and the trials); the simulator executes invalid plans on purpose (a push on a stem must
show its safety risk). It only refuses a plan it cannot turn into motions:

* every primitive and arm is a token of the ontology (ontology/greenhouse.yaml);
* every object has a centre in the scene, to aim at (Eq. (25));
* a push has a target in the scene other than the pushed object, since the push direction
  of Eq. (27) points from the occluder at the target. Whether the push acts on the target is
  asked of the rule ``push_on_target`` (asp/verify/precondition.lp), not restated here;
* the proxy arms (``reach=True``) reach the object: a sphere of ``reach_radius_m`` around the
  shoulder (the robot's reach is the motion gate's).

Each reason is an :class:`Unexecutable`: a code, the step (from 1) and a sentence that reads
``action <n>: ...`` (n from 0). A push that names no displacement gets :func:`default_push_m`,
asp/domain.lp's. The scene is the admitted :class:`~agrilogic.scene.Scene` the plan's ids refer
to: an object's centre is its ``center_3d`` extra, its simulated part ``sim_part`` and its visible
fraction ``visible_fraction``; the camera is the scene's ``camera`` extra.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from agrilogic.errors import RulesError
from agrilogic.ontology import Ontology
from agrilogic.plan import Action, Plan
from agrilogic.scene import Scene, scene_from_json
from agrilogic.sim.outcome import ExecConfig
from agrilogic.solver.ruleset import RuleSet
from agrilogic.solver.vocabulary import vocabulary_program

# The robot's shoulder height (embedded model, torso upright) for the proxy's reach sphere.
SHOULDER_B = {"primary": np.array([0.0, -0.22, 1.37]), "secondary": np.array([0.0, 0.22, 1.37])}
#: The rule of asp/verify/precondition.lp that says a push must not act on the target.
PUSH_ON_TARGET = "push_on_target"


@dataclass(frozen=True)
class Unexecutable:
    """Why the simulator cannot execute a plan.

    Attributes:
        code: ``no_actions``, ``unknown_primitive``, ``unknown_arm``, ``not_in_scene``,
            ``push_without_target`` or ``out_of_reach`` (the proxy arms' reach sphere).
        step: the action, from 1 (a :class:`~agrilogic.violation.Violation`'s step); None: the plan.
        message: the sentence (``action <n>: ...``, n from 0).
    """

    code: str
    step: int | None
    message: str


def look_scene(graph: Mapping[str, object]) -> Scene:
    """A ground-truth scene graph the simulator rendered (agrilogic/sim/ground_truth.py) as a Scene."""
    return scene_from_json(dict(graph), str(graph["scene_id"]))


def points_b(scene: Scene) -> dict[int, np.ndarray]:
    """Object centres in the base frame, Eq. (25): p^B = T_BC p^C."""
    t = np.asarray(scene.extras["camera"]["T_base_camera"], dtype=float)
    return {o.id: t[:3, :3] @ np.asarray(o.extras["center_3d"], float) + t[:3, 3] for o in scene.objects}


def visible_fraction(scene: Scene, part: int | None) -> float:
    """The visible fraction of the scene object rendered from sim part ``part`` (0 if none)."""
    for o in scene.objects:
        if o.extras["sim_part"] == part:
            return float(o.extras["visible_fraction"])
    return 0.0


@lru_cache(maxsize=1)
def _packaged() -> tuple[RuleSet, Ontology]:
    return RuleSet.load(), Ontology.load()


def default_push_m(rules: RuleSet | None = None) -> float:
    """The push displacement alpha of Eq. (28) a plan gets when it names none [m]: the
    ``default_push_mm`` of asp/domain.lp (``#const push_displacement_mm``), as the planners use."""
    return _push_m(rules) if rules is not None else _packaged_push_m()


@lru_cache(maxsize=1)
def _packaged_push_m() -> float:
    return _push_m(_packaged()[0])


def _push_m(rules: RuleSet) -> float:
    shown = rules.solve("domain", (), "#show default_push_mm/1.\n")
    for s in shown:
        if s.name == "default_push_mm" and len(s.arguments) == 1:
            return s.arguments[0].number / 1000.0
    raise RulesError("asp/domain.lp must define default_push_mm/1 (millimetres)")


def pushes_on_target(plan: Plan, rules: RuleSet | None = None,
                     onto: Ontology | None = None) -> frozenset[int]:
    """The steps (from 1) where ``plan`` pushes its own target: the ``push_on_target``
    violations the verifier's rules derive from the plan's candidate atoms alone."""
    default_rules, default_onto = _packaged()
    rules, onto = rules or default_rules, onto or default_onto
    text = "".join(f"{a}.\n" for a in plan.candidate_atoms())
    shown = rules.solve("verify", vocabulary_program(onto), text)
    return frozenset(s.arguments[1].number for s in shown
                     if s.name == "violation" and len(s.arguments) == 4
                     and str(s.arguments[0]) == PUSH_ON_TARGET)


def executable_reasons(plan: Plan, cfg: ExecConfig, pts: Mapping[int, np.ndarray],
                       reach: bool = True, onto: Ontology | None = None) -> list[Unexecutable]:
    """Why the simulator cannot execute ``plan`` (see the module docstring); [] = it can.

    Args:
        plan: the plan (not necessarily valid).
        cfg: the execution parameters (``reach_radius_m`` of the proxy arms; ``rules``, the rules the
            plan was verified with).
        pts: object centres in B [m] (:func:`points_b`).
        reach: check the proxy arms' reach sphere (the robot's reach is the gate's).
    """
    onto = onto or _packaged()[1]
    if not plan.actions:
        return [Unexecutable("no_actions", None, "plan has no actions to execute")]
    target = plan.target_id
    on_target = _pushes_on_target(plan.actions, target, pts, onto, cfg.rules)
    reasons: list[Unexecutable] = []
    for n, a in enumerate(plan.actions):
        def why(code: str, text: str, n: int = n) -> None:
            reasons.append(Unexecutable(code, n + 1, f"action {n}: {text}"))

        if a.primitive not in onto.primitives:
            why("unknown_primitive", f"unknown primitive {a.primitive!r}")
        if a.arm not in onto.arms:
            why("unknown_arm", f"unknown arm {a.arm!r}")
        if a.object_id not in pts:
            why("not_in_scene", f"object {a.object_id!r} is not in the scene")
            continue
        if a.primitive == "push" and (target is None or target not in pts or n in on_target):
            why("push_without_target", "push needs a target_id other than the occluder")
        if reach and a.arm in onto.arms and \
                np.linalg.norm(pts[a.object_id] - SHOULDER_B[a.arm]) > cfg.reach_radius_m:
            why("out_of_reach", f"object {a.object_id} is out of the {a.arm} arm's reach")
    return reasons


def _pushes_on_target(actions: Sequence[Action], target: int | None, pts: Mapping[int, np.ndarray],
                      onto: Ontology, rules: RuleSet | None) -> frozenset[int]:
    """The indices (from 0) of the pushes on ``target`` itself, by :func:`pushes_on_target`.

    Only the placed pushes and the target enter that rule, so the plan asked about holds just
    those (the task and the arms do not enter it: any token of the ontology stands in)."""
    if target is None or target not in pts:
        return frozenset()
    pushes = [(n, a.object_id) for n, a in enumerate(actions) if a.primitive == "push" and a.object_id in pts]
    if not pushes:
        return frozenset()
    asked = Plan(onto.tasks[0], target, True,
                 tuple(Action("push", onto.arms[0], int(oid)) for _, oid in pushes))
    return frozenset(pushes[k - 1][0] for k in pushes_on_target(asked, rules, onto))
