"""Reference labels by the paper's rule sheet (Section 4.2), computed from ground truth.

The rules live in ``asp/reference.lp`` (read and edit them there), solved with clingo
together with ``asp/agronomy.lp``, whose constants they share. This module only writes the
ground-truth inputs (visible fractions, depths, occlusions, true radii and surface gaps) as
facts and reads back the task and the ranked candidate targets:

R1 harvest  a visible ripe fruit. Rank: not occluded by a rigid organ, then not by a leaf,
            then nearest, then lowest id.
R2 prune    no ripe fruit and at least ``sheet_leaf_min`` visible leaves. Rank: the leaf
            occluding the most fruits, then the largest box, then nearest, then lowest id.
R3 thin     a dense unripe cluster (true surface gaps). Rank: the largest group of unripe
            fruits linked by ``near`` (≥ cluster_min), the smallest box, the smallest true
            radius, lowest id.
R4 idle     otherwise; no target.

Feasibility (Section 4.2: "under the local canopy context and immediate feasibility
constraints"): with a motion gate, the reference target is the first candidate in rank
order whose reference plan (push each flexible occluder with the secondary arm, then
approach with the primary arm) the gate accepts on the ground-truth scene (at most
``MAX_SCREENED`` candidates are screened); the labels say
how many candidates were tried and whether the chosen one is feasible. Without a gate the
first candidate is the target (``reference_feasible`` is None). ``reference_push_tier`` is how
the gate's kept push of the accepted reference plan is ranked (motion/clearing.py
``clearance_tier``: 0 an edge start predicted to clear, 1 a start inside the leaf's box
predicted to clear, 2 predicted not to clear; the worst over the plan's pushes; None without a
push or a gate): ``campaign --cart push`` parks the cart for a better one
(agrilogic/eval/trial/observe.py).
Cooperation (Eq. (31)), rule ``access`` (:data:`COOPERATION_RULE`): the chosen target is
``occluded`` by a leaf (flexible) *and* the approach alone would not give access: the
success rule's access-ray test from the approach pose, on the canopy as drawn
(agrilogic/sim/approach_access.py, written as the FACT ``sheet_access``), finds a leaf on
a ray. A leaf target (prune) is reached, not looked at, and keeps the occlusion reading.
Rule ``occlusion`` (:data:`OLD_COOPERATION_RULE`, labels without ``cooperation_rule``, and
what the sheet gives when no ray test was run): occluded by a leaf is cooperative. The
labels carry both readings (``cooperation``, ``cooperation_occlusion``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, TypedDict

import clingo
import numpy as np

from agrilogic.ontology import Ontology
from agrilogic.plan import Action, Plan
from agrilogic.sim.access import AccessCheck
from agrilogic.sim.canopy import Canopy
from agrilogic.sim.executable import default_push_m, look_scene
from agrilogic.sim.ground_truth import graph_records
from agrilogic.solver.ruleset import packaged_dir
from motion.clearing import clearance_tier

if TYPE_CHECKING:
    from motion.feasibility import FeasibilityGate
    from motion.report import FeasibilityReport

SHEET_FILES = ("agronomy.lp", "reference.lp")
MAX_SCREENED = 8  # candidates screened by the gate at most, in rank order
UNIT = 10_000  # fractions are written in 1/10000
COOPERATION_RULE = "access"  # a leaf occludes the target and the approach alone has no access
OLD_COOPERATION_RULE = "occlusion"  # a leaf occludes the target (labels before the access rule)


@dataclass(frozen=True)
class RuleSheet:
    """Overrides of the rule sheet's ``#const``s (asp/reference.lp, asp/agronomy.lp), e.g.
    ``RuleSheet((("sheet_leaf_min", 4),))``; empty = the values in the files."""

    consts: tuple[tuple[str, int], ...] = field(default=())


def _area(bbox: Iterable[float | int | str]) -> int:
    """The box area in square pixels, rounded like box/5 of the FACTs (agrilogic/facts.py)."""
    x1, y1, x2, y2 = (int(round(float(v))) for v in bbox)
    return (x2 - x1) * (y2 - y1)


def sheet_facts(graph: Mapping[str, object], canopy: Canopy,
                access: Mapping[int, AccessCheck] | None = None) -> str:
    """The ground-truth inputs of asp/reference.lp, one fact per line, sorted; ``access``:
    the approach-alone ray test per fruit (ground-truth id), written as ``sheet_access``."""
    onto = Ontology.load()
    objs = {int(o["id"]): o for o in graph_records(graph, "objects")}
    out: list[str] = []
    for i, o in objs.items():
        cls = str(o["class"])
        out += [f"sheet_obj({i},{cls}).", f"sheet_rigidity({i},{onto.rigidity(cls)}).",
                f"sheet_visible({i},{round(float(o['visible_fraction']) * UNIT)}).",
                f"sheet_depth({i},{round(float(o['depth']) * 1e6)}).",
                "sheet_area({},{}).".format(i, _area(o["bbox"]))]
        if any(onto.ripeness(cls, str(c)) == "ripe" for c in o["attributes"]):  # Eq. (16)
            out.append(f"sheet_ripe({i}).")
        for j, frac in dict(o.get("hidden_by", {})).items():
            out.append(f"sheet_hides({int(j)},{i},{round(float(frac) * UNIT)}).")
    for r in graph_records(graph, "relations"):
        if r["predicate"] in ("occluded", "near"):
            out.append(f"sheet_{r['predicate']}({int(r['subject'])},{int(r['object'])}).")
    fruits = {i: canopy.part(int(o["sim_part"])).geoms[0] for i, o in objs.items()
              if o["class"] == "fruit"}
    for i, g in fruits.items():
        out.append(f"sheet_radius({i},{round(float(g.size[0]) * 1e6)}).")
        for j, h in fruits.items():
            if i < j and "red" not in objs[i]["attributes"] and "red" not in objs[j]["attributes"]:
                gap = float(np.linalg.norm(np.subtract(g.pos, h.pos))) - g.size[0] - h.size[0]
                out.append(f"sheet_gap({i},{j},{round(gap * 1e6)}).")
    for i, check in (access or {}).items():
        out.append(f"sheet_access({int(i)},{check.rays},{check.leaf_blocked}).")
    if access is not None:
        out.append("sheet_access_tested.")
    return "\n".join(sorted(out))


class SheetSolution(TypedDict):
    """What asp/reference.lp shows, read back: the task, its rule's count, the ranked candidates, the
    cooperative ones (and those by occlusion alone), the sheet's constants and each candidate's occluders."""

    task: str
    count: int
    ranked: list[int]
    cooperative: set[int]
    cooperative_occlusion: set[int]
    consts: dict[str, int]
    occluders: dict[int, list[tuple[int, str]]]


def solve_sheet(facts: str, sheet: RuleSheet = RuleSheet()) -> SheetSolution:
    """Solve asp/reference.lp on ``facts``: task, rule text, ranked candidates, cooperation."""
    args = ["--warn=none", *(f"-c{k}={v}" for k, v in sheet.consts)]
    ctl = clingo.Control(args)
    for name in SHEET_FILES:
        ctl.load(str(packaged_dir() / name))
    ctl.add("base", [], facts)
    ctl.ground([("base", [])])
    shown: list[clingo.Symbol] = []
    ctl.solve(on_model=lambda m: shown.extend(m.symbols(shown=True)))
    task, count = "idle", 0
    ranks: list[tuple[int, int]] = []
    coop: set[int] = set()
    coop_occlusion: set[int] = set()
    occluders: dict[int, list[tuple[int, str]]] = {}
    consts: dict[str, int] = {}
    for s in shown:
        a = s.arguments
        if s.name == "sheet_task":
            task = a[0].name
        elif s.name == "sheet_rule":
            count = a[1].number
        elif s.name == "sheet_rank":
            ranks.append((a[1].number, a[0].number))
        elif s.name == "sheet_coop":
            coop.add(a[0].number)
        elif s.name == "sheet_coop_occlusion":
            coop_occlusion.add(a[0].number)
        elif s.name == "sheet_occluder":
            occluders.setdefault(a[0].number, []).append((a[1].number, a[2].name))
        elif s.name == "sheet_const":
            consts[a[0].string] = a[1].number
    return {"task": task, "count": count, "ranked": [i for _, i in sorted(ranks)],
            "cooperative": coop, "cooperative_occlusion": coop_occlusion, "consts": consts,
            "occluders": {i: sorted(v) for i, v in occluders.items()}}


def _rule_text(task: str, count: int, consts: dict[str, int]) -> str:
    return {"harvest": f"R1 harvest: {count} visible ripe fruit",
            "prune": f"R2 prune: {count} visible leaves >= {consts.get('sheet_leaf_min')}",
            "thin": f"R3 thin: dense unripe cluster of {count} fruits",
            }.get(task, "R4 idle: no ripe fruit, light foliage, no dense cluster")


def reference_plan(task: str, target: int, flexible: list[int]) -> Plan:
    """The plan a reference decision stands for: push every flexible occluder in ``flexible``
    (those of a cooperative target; none otherwise) with the secondary arm (α of Eq. (28):
    asp/domain.lp's default push, 0.08 m), then approach the target with the primary arm."""
    alpha_m = default_push_m()
    pushes = tuple(Action("push", "secondary", j, alpha_m) for j in flexible)
    return Plan(task, target, bool(flexible), (*pushes, Action("approach", "primary", target)))


def reference_labels(graph: Mapping[str, object], canopy: Canopy,
                     sheet: RuleSheet = RuleSheet(), gate: FeasibilityGate | None = None,
                     access: Mapping[int, AccessCheck] | None = None) -> dict[str, object]:
    """Task, cooperation flag and reference target for a ground-truth scene graph.

    ``gate``: a ``motion.feasibility.FeasibilityGate``; the target is then the first ranked
    candidate whose reference plan it accepts on ``graph`` (see the module docstring).
    ``access``: the approach-alone ray test per fruit (agrilogic/sim/approach_access.py);
    None labels cooperation by occlusion alone (``cooperation_rule`` says which).
    """
    solved = solve_sheet(sheet_facts(graph, canopy, access), sheet)
    coop: set[int] = solved["cooperative"]
    objs = {int(o["id"]): o for o in graph_records(graph, "objects")}
    occluders: dict[int, list[tuple[int, str]]] = solved["occluders"]

    def occluding(cand: int, rigidity: str) -> list[int]:  # as asp/reference.lp shows them
        return [j for j, r in occluders.get(cand, []) if r == rigidity]

    task, ranked = str(solved["task"]), list(solved["ranked"])
    target: int | None = ranked[0] if ranked else None
    feasible: bool | None = None
    tried, codes = 0, []
    push_tier: int | None = None
    if gate is not None and ranked:
        feasible = False
        scene = look_scene(graph)
        for cand in ranked[:MAX_SCREENED]:
            tried += 1
            pushed = occluding(cand, "flexible") if cand in coop else []
            report = gate.screen_plan(reference_plan(task, cand, pushed), scene)
            if report.feasible:
                target, feasible, push_tier = cand, True, worst_push_tier(report)
                break
            codes.append(sorted({v.code for v in report.violations if v.is_error}))
        if not feasible:
            target = ranked[0]
    flex = occluding(target, "flexible") if target is not None else []
    check = None if access is None or target is None else access.get(target)
    return {
        "task": task,
        "cooperation": target in coop,
        "cooperation_rule": OLD_COOPERATION_RULE if access is None else COOPERATION_RULE,
        "cooperation_occlusion": target in solved["cooperative_occlusion"],
        "approach_access": None if check is None else check.to_json(),
        "target_id": target,
        "target_sim_part": None if target is None else int(objs[target]["sim_part"]),
        "flexible_occluders": flex,
        "rigid_occluders": occluding(target, "rigid") if target is not None else [],
        "rule": _rule_text(task, int(solved["count"]), solved["consts"]),
        "rule_sheet": dict(sorted(solved["consts"].items())),
        "candidates": ranked,
        "reference_feasible": feasible,
        "candidates_tried": tried,
        "infeasible_candidates": codes,
        "reference_push_tier": push_tier,
    }


def worst_push_tier(report: FeasibilityReport) -> int | None:
    """The worst ``clearance_tier`` (motion/clearing.py) of the pushes ``report`` kept; None: no push."""
    tiers = [clearance_tier(a.push_candidate, float("nan") if a.predicted_clearance is None
                            else float(a.predicted_clearance))
             for a in report.actions if a.primitive == "push" and a.push_candidate is not None]
    return max(tiers) if tiers else None
