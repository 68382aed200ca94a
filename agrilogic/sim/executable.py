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

Each reason reads ``action <n>: ...`` (n from 0), the shape the trials' screening parses.
A push that names no displacement gets :func:`default_push_m`, asp/domain.lp's.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache

import numpy as np

from agrilogic.errors import RulesError
from agrilogic.ontology import Ontology
from agrilogic.plan import Action, Plan
from agrilogic.sim.ground_truth import graph_block, graph_records
from agrilogic.sim.outcome import ExecConfig
from agrilogic.solver.ruleset import RuleSet
from agrilogic.solver.vocabulary import vocabulary_program

# The robot's shoulder height (embedded model, torso upright) for the proxy's reach sphere.
SHOULDER_B = {"primary": np.array([0.0, -0.22, 1.37]), "secondary": np.array([0.0, 0.22, 1.37])}
#: The rule of asp/verify/precondition.lp that says a push must not act on the target.
PUSH_ON_TARGET = "push_on_target"


def points_b(scene: Mapping[str, object]) -> dict[int, np.ndarray]:
    """Object centres in the base frame, Eq. (25): p^B = T_BC p^C."""
    t = np.asarray(graph_block(scene, "camera")["T_base_camera"], dtype=float)
    return {int(o["id"]): t[:3, :3] @ np.asarray(o["center_3d"], float) + t[:3, 3]
            for o in graph_records(scene, "objects")}


def visible_fraction(graph: Mapping[str, object], part: int | None) -> float:
    """The visible fraction of the scene object rendered from sim part ``part`` (0 if none)."""
    for o in graph_records(graph, "objects"):
        if o["sim_part"] == part:
            return float(o["visible_fraction"])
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


def executable_reasons(plan: Mapping[str, object], cfg: ExecConfig, pts: Mapping[int, np.ndarray],
                       reach: bool = True, onto: Ontology | None = None) -> list[str]:
    """Why the simulator cannot execute ``plan`` (see the module docstring); [] = it can.

    Args:
        plan: the core plan JSON (not necessarily valid).
        cfg: the execution parameters (``reach_radius_m`` of the proxy arms; ``rules``, the rules the
            plan was verified with).
        pts: object centres in B [m] (:func:`points_b`).
        reach: check the proxy arms' reach sphere (the robot's reach is the gate's).
    """
    onto = onto or _packaged()[1]
    actions = plan.get("actions")
    if not isinstance(actions, list) or not actions:
        return ["plan has no actions to execute"]
    target = plan.get("target_id")
    on_target = _pushes_on_target(actions, target, pts, onto, cfg.rules)
    reasons: list[str] = []
    for n, a in enumerate(actions):
        if not isinstance(a, dict):
            reasons.append(f"action {n}: not an object")
            continue
        prim, arm, oid = a.get("primitive"), a.get("arm"), a.get("object_id")
        if prim not in onto.primitives:
            reasons.append(f"action {n}: unknown primitive {prim!r}")
        if arm not in onto.arms:
            reasons.append(f"action {n}: unknown arm {arm!r}")
        if not isinstance(oid, int) or oid not in pts:
            reasons.append(f"action {n}: object {oid!r} is not in the scene")
            continue
        if prim == "push" and (not isinstance(target, int) or target not in pts or n in on_target):
            reasons.append(f"action {n}: push needs a target_id other than the occluder")
        if reach and arm in onto.arms and \
                np.linalg.norm(pts[oid] - SHOULDER_B[str(arm)]) > cfg.reach_radius_m:
            reasons.append(f"action {n}: object {oid} is out of the {arm} arm's reach")
    return reasons


def _pushes_on_target(actions: list[object], target: object, pts: Mapping[int, np.ndarray],
                      onto: Ontology, rules: RuleSet | None) -> frozenset[int]:
    """The indices (from 0) of the pushes on ``target`` itself, by :func:`pushes_on_target`.

    Only the placed pushes and the target enter that rule, so the plan asked about holds just
    those (the task and the arms do not enter it: any token of the ontology stands in)."""
    if not isinstance(target, int) or target not in pts:
        return frozenset()
    pushes = [(n, a["object_id"]) for n, a in enumerate(actions) if isinstance(a, dict)
              and a.get("primitive") == "push" and isinstance(a.get("object_id"), int)
              and a["object_id"] in pts]
    if not pushes:
        return frozenset()
    asked = Plan(onto.tasks[0], target, True,
                 tuple(Action("push", onto.arms[0], int(oid)) for _, oid in pushes))
    return frozenset(pushes[k - 1][0] for k in pushes_on_target(asked, rules, onto))
