"""Reference labels by the paper's rule sheet (Section 4.2), computed from ground truth.

The rules are applied in order; the first that fires decides the task. They are
written out, with their thresholds, in ``docs/sim.md``.

R1 harvest  at least one visible ripe (red) fruit. Target: the ripe fruit with the best
            immediate access: not occluded by a rigid organ, then not occluded by a leaf,
            then nearest (smallest depth), then lowest id.
R2 prune    no ripe fruit and at least ``leaf_min_count`` visible leaves (foliage removal
            needed). Target: the leaf that hides the most fruit (sum of the fractions of
            fruit masks it hides), then the nearest leaf, then lowest id.
R3 thin     no ripe fruit, fewer leaves, and a dense unripe cluster: at least
            ``cluster_min_size`` unripe fruits linked by surface gaps of at most
            ``cluster_gap_m``. Target: in the largest cluster (ties: the nearest), the
            smallest fruit, then the least occluded, then lowest id.
R4 idle     otherwise; no target.
Cooperation (Eq. (31)): the target is ``occluded`` by at least one flexible object (a
leaf, Eq. (17)); a rigid occluder alone never asks for the secondary arm.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from agrilogic.sim.canopy import Canopy
from agrilogic.sim.ground_truth import graph_records

RIGID = ("stem", "pedicel", "fruit")


@dataclass(frozen=True)
class RuleSheet:
    """Thresholds of the reference-label rules."""

    leaf_min_count: int = 5  # delta_leaf of Algorithm 1
    cluster_min_size: int = 3
    cluster_gap_m: float = 0.010
    min_target_visible_fraction: float = 0.05


def _occluders(graph: dict[str, object], oid: int) -> list[int]:
    return [int(r["object"]) for r in graph_records(graph, "relations")
            if r["subject"] == oid and r["predicate"] == "occluded"]


def reference_labels(graph: dict[str, object], canopy: Canopy,
                     sheet: RuleSheet = RuleSheet()) -> dict[str, object]:
    """Task, cooperation flag and reference target for a ground-truth scene graph."""
    objs = {int(o["id"]): o for o in graph_records(graph, "objects")}
    cls = {i: str(o["class"]) for i, o in objs.items()}

    def ok(i: int) -> bool:
        return float(objs[i]["visible_fraction"]) >= sheet.min_target_visible_fraction

    fruits = [i for i in objs if cls[i] == "fruit" and ok(i)]
    ripe = [i for i in fruits if "red" in objs[i]["attributes"]]
    leaves = [i for i in objs if cls[i] == "leaf"]
    hidden = {i: dict(objs[i].get("hidden_by", {})) for i in objs}

    def rigid_occ(i: int) -> bool:
        return any(cls[j] in RIGID for j in _occluders(graph, i))

    def flex_occ(i: int) -> bool:
        return any(cls[j] == "leaf" for j in _occluders(graph, i))

    def depth(i: int) -> float:
        return float(objs[i]["depth"])

    task, target, rule = "idle", None, "R4 idle: no ripe fruit, light foliage, no dense cluster"
    if ripe:
        task, rule = "harvest", f"R1 harvest: {len(ripe)} visible ripe fruit"
        target = min(ripe, key=lambda i: (rigid_occ(i), flex_occ(i), depth(i), i))
    elif len(leaves) >= sheet.leaf_min_count:
        task = "prune"
        rule = f"R2 prune: {len(leaves)} visible leaves >= {sheet.leaf_min_count}"

        def hides(leaf: int) -> float:
            return sum(float(hidden[f].get(str(leaf), 0.0)) for f in fruits)

        target = min(leaves, key=lambda i: (-round(hides(i), 4), depth(i), i))
    else:
        clusters = _clusters([i for i in fruits if "red" not in objs[i]["attributes"]],
                             objs, canopy, sheet)
        if clusters:
            best = min(clusters, key=lambda c: (-len(c), float(np.mean([depth(i) for i in c]))))
            task = "thin"
            rule = f"R3 thin: dense unripe cluster of {len(best)} fruits"

            def radius(i: int) -> float:
                return float(canopy.part(int(objs[i]["sim_part"])).geoms[0].size[0])

            target = min(best, key=lambda i: (round(radius(i), 5),
                                              -float(objs[i]["visible_fraction"]), i))
    occ = _occluders(graph, target) if target is not None else []
    flex = [j for j in occ if cls[j] == "leaf"]
    return {
        "task": task,
        "cooperation": bool(flex),
        "target_id": target,
        "target_sim_part": None if target is None else int(objs[target]["sim_part"]),
        "flexible_occluders": flex,
        "rigid_occluders": [j for j in occ if cls[j] in RIGID],
        "rule": rule,
        "rule_sheet": asdict(sheet),
    }


def _clusters(unripe: list[int], objs: dict[int, dict[str, Any]], canopy: Canopy,
              sheet: RuleSheet) -> list[list[int]]:
    """Connected groups of unripe fruits with surface gaps <= cluster_gap_m (true geometry)."""
    geo = {}
    for i in unripe:
        g = canopy.part(int(objs[i]["sim_part"])).geoms[0]
        geo[i] = (np.asarray(g.pos), g.size[0])
    seen: set[int] = set()
    out = []
    for i in unripe:
        if i in seen:
            continue
        group, stack = [], [i]
        seen.add(i)
        while stack:
            a = stack.pop()
            group.append(a)
            for b in unripe:
                if b not in seen and np.linalg.norm(geo[a][0] - geo[b][0]) - geo[a][1] - \
                        geo[b][1] <= sheet.cluster_gap_m:
                    seen.add(b)
                    stack.append(b)
        if len(group) >= sheet.cluster_min_size:
            out.append(sorted(group))
    return out
