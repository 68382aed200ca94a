"""The closed loop's revisions (agrilogic/sim/push_loop.py): proposed from the look after a push and
verified by clingo with the trial's rules.

A revision is the whole sequence so far, one more push and the approach on the target. The push
acts on the leaves the look found on the access rays (most rays first), then on the leaves
already pushed (the last first): the first of these cumulative plans the verifier accepts is the
revision; when none is accepted, the first one's violations are the reason. The verifier runs
the rules in ``asp/`` with ``max_pushes_per_object`` set to ``--max-pushes`` (a leaf may be
pushed again); every other rule is the one the plan was verified with, on the same admitted
FACTs. No rule is re-stated here.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

from agrilogic.errors import InputError
from agrilogic.facts import FactSet
from agrilogic.plan import Action, Plan
from agrilogic.scene import Scene
from agrilogic.sim.push_loop import LoopConfig, Revision
from agrilogic.solver import consts
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier

REVISION_CONSTANT = "max_pushes_per_object"


@lru_cache(maxsize=1)
def plan_actions_bound() -> int:
    """The most actions a plan holds: ``max_actions`` of the packaged rules (asp/domain.lp)."""
    known = consts.definitions((f.display, f.statements) for f in RuleSet.load().files)
    return int(known["max_actions"].default)


def check_max_pushes(max_pushes: int) -> None:
    """``--max-pushes`` of ``sim run`` and ``campaign``: one line (InputError) outside 1..N, N the
    plan's action bound less the approach (:func:`plan_actions_bound`)."""
    most = plan_actions_bound()
    if not 1 <= max_pushes <= most - 1:
        raise InputError("--max-pushes", f"must be in 1..{most - 1} (a plan holds at most {most} actions), "
                                         f"got {max_pushes}")


def revision_verifier(rules: Sequence[str], constants: Sequence[str], max_pushes: int) -> Verifier:
    """The verifier of revisions: the trial's rules and constants, a leaf pushed up to
    ``max_pushes`` times (a ``-c max_pushes_per_object`` of the user's is replaced)."""
    kept = [c for c in constants if c.split("=", 1)[0].strip() != REVISION_CONSTANT]
    return Verifier(RuleSet.load(list(rules), [*kept, f"{REVISION_CONSTANT}={int(max_pushes)}"]))


class ClingoReviser:
    """Proposes revisions of ``plan`` and asks ``verifier`` (clingo) about each."""

    def __init__(self, verifier: Verifier, facts: FactSet, plan: Plan) -> None:
        self.verifier, self.facts, self.plan = verifier, facts, plan

    def candidates(self, executed: Sequence[Action], blocking: Sequence[int]) -> list[int]:
        """The objects a revision may push, in the order they are tried."""
        pushed = [a.object_id for a in executed if a.primitive == "push"]
        out: list[int] = []
        for oid in [*blocking, *reversed(pushed)]:
            if oid not in out:
                out.append(int(oid))
        return out

    def cumulative(self, executed: Sequence[Action], object_id: int, target_id: int) -> Plan:
        """The executed actions, one more push on ``object_id`` and the approach on ``target_id``."""
        displacement_m = None
        for a in executed:  # a leaf pushed again keeps its push's displacement
            if a.primitive == "push" and a.object_id == object_id and a.displacement_m is not None:
                displacement_m = a.displacement_m
        push = Action("push", "secondary", int(object_id), displacement_m)
        return Plan(self.plan.task, target_id, True,
                    (*executed, push, Action("approach", "primary", target_id)))

    def __call__(self, executed: Sequence[Action], blocking: Sequence[int], scene: Scene) -> Revision:
        first: Revision | None = None
        target = self.plan.target_id
        for oid in self.candidates(executed, blocking):
            if target is None:  # a plan that pushed has a target (agrilogic/sim/executable.py)
                break
            plan = self.cumulative(executed, oid, target)
            check = self.verifier.check(self.facts, plan)
            errors = [v for v in check.violations if v.is_error]
            rev = Revision(plan, check.valid, tuple(v.code for v in errors),
                           "; ".join(v.message for v in errors) or None)
            if rev.verified:
                return rev
            first = first or rev
        return first or Revision(None, False, (), "no object to push: the look found no leaf in the way "
                                                  "and nothing was pushed")


def loop_config(protocol: str, max_pushes: int, rules: Sequence[str], constants: Sequence[str],
                facts: FactSet, plan: Plan, at_max_pushes: str = "stop", aim: str = "none") -> LoopConfig:
    """The execution's loop settings for one plan (a reviser only for ``closed``)."""
    if protocol != "closed":
        return LoopConfig(protocol, max_pushes, at_max_pushes=at_max_pushes, aim=aim)
    return LoopConfig(protocol, max_pushes,
                      ClingoReviser(revision_verifier(rules, constants, max_pushes), facts, plan),
                      at_max_pushes=at_max_pushes, aim=aim)
