"""Synthetic scenes of a given size for the benchmarks (deterministic per seed)."""

from __future__ import annotations

import random
from typing import Any

CLASSES = ("fruit", "leaf", "stem", "pedicel")
PREDICATES = ("occluded", "attached_to", "near", "in_front_of")


def synthetic_scene(n_objects: int, n_relations: int, seed: int = 0) -> dict[str, Any]:
    """A scene with object 1 a ripe fruit occluded by leaf 2, the rest random."""
    rnd = random.Random(seed)
    objects: list[dict[str, Any]] = [
        {"id": 1, "class": "fruit", "bbox": [600, 300, 660, 360], "score": 0.95, "attributes": ["red"]},
        {"id": 2, "class": "leaf", "bbox": [580, 280, 700, 350], "score": 0.9},
    ]
    for i in range(3, n_objects + 1):
        cls = rnd.choice(CLASSES)
        x, y = rnd.uniform(0, 1200), rnd.uniform(0, 650)
        obj: dict[str, Any] = {"id": i, "class": cls, "bbox": [x, y, x + rnd.uniform(10, 80), y + rnd.uniform(10, 70)],
                               "score": round(rnd.uniform(0.3, 1.0), 3)}
        if cls == "fruit":
            obj["attributes"] = [rnd.choice(("green", "yellow"))]
        objects.append(obj)
    relations: list[dict[str, Any]] = [{"subject": 1, "predicate": "occluded", "object": 2, "score": 0.8}]
    seen = {(1, 2)}
    while len(relations) < n_relations and n_objects > 1:
        a, b = rnd.randint(1, n_objects), rnd.randint(1, n_objects)
        if a == b or (a, b) in seen or a == 1:
            continue
        seen.add((a, b))
        relations.append({"subject": a, "predicate": rnd.choice(PREDICATES), "object": b,
                          "score": round(rnd.uniform(0.2, 1.0), 3)})
    return {"scene_id": f"synthetic-{n_objects}-{n_relations}-{seed}", "objects": objects, "relations": relations}


FIG4_PLAN = {
    "task": "harvest", "target_id": 1, "cooperation": True,
    "actions": [{"primitive": "push", "arm": "secondary", "object_id": 2, "displacement": 0.08},
                {"primitive": "approach", "arm": "primary", "object_id": 1}],
    "evidence": {"attributes": [[1, "ripe"], [2, "flexible"]], "relations": [[1, "occluded", 2]]},
}
