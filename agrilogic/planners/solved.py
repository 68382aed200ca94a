"""Reading plans back from answer sets of the plan-space programs (generate.lp and friends)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import clingo

from agrilogic.plan import Action, Plan


def plan_from_symbols(shown: Sequence[clingo.Symbol]) -> Plan:
    """The plan that the ``cand_*`` atoms of a model describe."""
    task = "idle"
    target: int | None = None
    coop = False
    push_mm = None
    actions: dict[int, tuple[str, str, int]] = {}
    displacement_mm: dict[int, int] = {}
    attrs: list[tuple[int, str]] = []
    rels: list[tuple[int, str, int]] = []
    for s in shown:
        args = s.arguments
        if s.name == "cand_task":
            task = str(args[0])
        elif s.name == "cand_target":
            target = args[0].number
        elif s.name == "cand_coop":
            coop = args[0].number == 1
        elif s.name == "default_push_mm":
            push_mm = args[0].number
        elif s.name == "cand_action":
            actions[args[0].number] = (str(args[1]), str(args[2]), args[3].number)
        elif s.name == "cand_displacement":
            displacement_mm[args[0].number] = args[1].number
        elif s.name == "cand_evidence_attr":
            attrs.append((args[0].number, _token(args[1])))
        elif s.name == "cand_evidence_rel":
            rels.append((args[0].number, _token(args[1]), args[2].number))
    ordered = []
    for k in sorted(actions):
        primitive, arm, object_id = actions[k]
        mm = displacement_mm.get(k, push_mm)
        ordered.append(Action(primitive, arm, object_id, mm / 1000.0 if primitive == "push" and mm is not None
                              else None))
    return Plan(task, target, coop, tuple(ordered), tuple(sorted(attrs)), tuple(sorted(rels)))


def _token(sym: clingo.Symbol) -> str:
    return sym.string if sym.type == clingo.SymbolType.String else str(sym)


def decision_key(plan: Plan) -> tuple[Any, ...]:
    """What identifies a decision: task, target, cooperation and the action list."""
    return (plan.task, plan.target_id, plan.cooperation,
            tuple((a.primitive, a.arm, a.object_id) for a in plan.actions))


def exclusion_constraint(plan: Plan) -> str:
    """An integrity constraint that removes exactly this decision from the plan space."""
    body = [f"cand_task({plan.task})", f"cand_coop({int(plan.cooperation)})"]
    body.append("cand_no_target" if plan.target_id is None else f"cand_target({plan.target_id})")
    for k, a in enumerate(plan.actions, start=1):
        body.append(f"cand_action({k},{a.primitive},{a.arm},{a.object_id})")
    body.append(f"not action_at({len(plan.actions) + 1})")
    return ":- " + ", ".join(body) + ".\n"
