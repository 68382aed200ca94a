"""A second view when a decision rests on an uncertain FACT (``campaign --second-view``).

With ``--confidence reobserve`` (or ``conservative``) a plan whose decision rests on an uncertain
critical FACT (an ``occluded`` relation of its target scored below ``confidence_band``,
asp/confidence.lp) is withheld: the trial's outcome is ``re-observe``. With ``--second-view`` the
robot looks again instead: the camera moves :data:`OFFSET_M` sideways along its image x axis (a
small torso or cart shift; the base frame B stays where it was), the scene is rendered again and
perceived with the trial's perception (:mod:`agrilogic.eval.trial.observe_view`), the two scene
graphs are fused by 3-D position (:func:`perception.views.fuse.fuse_views`: the first view's ids
and camera, the larger score, the second view's objects and relations added), and the planner
plans again on the fused FACTs. The side is the one that uncovers the target: the camera moves
towards the target's side of the uncertain occluder in the first image (the nearer leaf then
shifts away from the target in the second image). A decision that still rests on an uncertain
FACT is withheld (``re-observe``), as without the second view.

The second view is taken once per trial (all planners share it) and only when some planner's
decision is withheld; the record's ``second_view`` block says what it saw, what the fusion
matched and added, and what it cost.

With ``--second-view always`` (no ``--confidence`` needed) every trial looks twice before any
planner decides: the camera moves :data:`OFFSET_M` along +x, and the fusion keeps only the second
view's fruits that the first view missed (:data:`ALWAYS_ADDS`) and the second view's relations
that name one of them (``second_relations="added"``, :func:`perception.views.fuse.fuse_views`). A
fruit hidden behind a leaf in the first view comes in with what the second view saw of it, and
with the ``occluded`` relations the first view's depth gives it (what hides it from the pose the
arms work from, :func:`perception.views.occluded.first_view_occluded`) and then with the box of what
the first camera sees of it (:func:`perception.views.visible.first_view_box`: the rules rank
thinning targets by visible box area), while the first view's own relations among the objects both
saw stand as they were. A first-view fruit that the second view adds again, because the first view
measured it at its leaf's depth, is dropped for the added one
(:func:`perception.views.duplicates.seen_twice`; the block's ``fusion.replaced``). The block's
``first`` is then null (no confidence check ran).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, cast

from agrilogic.eval.records.trial_json import SecondViewJson, ViewJson
from agrilogic.eval.trial.observe_view import View, look
from agrilogic.eval.trial.spec import TrialConfig
from agrilogic.facts import FactSet, build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.jsonio import JsonObject, JsonValue
from agrilogic.scene import scene_from_json
from agrilogic.sim.bundle import SimScene
from perception.relations.depth import DepthView
from perception.views.duplicates import seen_twice
from perception.views.fuse import Fusion, fuse_views
from perception.views.occluded import first_view_occluded
from perception.views.visible import first_view_box

#: How far the camera moves for the second view [m], along its image x axis.
OFFSET_M = 0.12
#: When the second view is taken: where a decision is withheld (needs ``--confidence``), or always.
WHEN = ("withheld", "always")
#: What ``always`` lets the second view add: the fruits the first view missed. A leaf seen only from
#: the second camera is most often one the first view saw whose box centre moved more than the
#: match radius, or a false detection, and as a pruning target it is one the first view cannot name.
ALWAYS_ADDS = frozenset({"fruit"})
IMAGE_NAME = "rgb-second.png"


@dataclass(frozen=True)
class SecondView:
    """The second view and the fused scene the planners plan on again.

    Attributes:
        view: the second view (its frame, ground truth and perceived graph).
        fusion: the fused scene and what matched, what was added.
        admitted: the fused scene's admitted FACTs (the trial's gates).
        real_ids: fused ids of objects with a simulated part behind them (not false detections).
        seconds: wall time of the render, perception, fusion and FACTs [s].
        replaced: (first-view id, added id) of each fruit seen twice whose first-view detection was
            dropped for the added one (``always`` only; :func:`perception.views.duplicates.seen_twice`).
    """

    view: View
    fusion: Fusion
    admitted: FactSet
    real_ids: frozenset[int]
    seconds: float
    replaced: tuple[tuple[int, int], ...] = ()

    @property
    def scene(self) -> Mapping[str, Any]:
        return self.fusion.scene

    def to_json(self) -> SecondViewJson:
        view = cast("ViewJson", self.view.to_json())  # observe_view.py (issue #26's file) types it dict[str, object]
        replaced: list[JsonValue] = [{"first": g, "fused": f} for g, f in self.replaced]
        fusion: JsonObject = {**self.fusion.to_json(), "replaced": replaced}
        return {**view, "fusion": fusion, "seconds": round(self.seconds, 4),
                "objects_fused": len(self.scene["objects"]), "relations_fused": len(self.scene["relations"])}


def camera_offset(scene: Mapping[str, Any], uncertain: Sequence[str]) -> tuple[float, float, float]:
    """The second camera's offset [m] (optical frame): towards the target's side of the first
    uncertain occluder (``rel(T,occluded,J)``) in the first image; +x when there is none."""
    boxes = {int(o["id"]): o["bbox"] for o in scene["objects"]}
    for fact in uncertain:
        inner = fact.removeprefix("rel(").removesuffix(")").split(",")
        if len(inner) == 3 and inner[1] == "occluded":
            t, j = (int(x) for x in (inner[0], inner[2]))
            if t in boxes and j in boxes:
                u_t, u_j = (0.5 * (boxes[i][0] + boxes[i][2]) for i in (t, j))
                return (OFFSET_M if u_t >= u_j else -OFFSET_M, 0.0, 0.0)
    return (OFFSET_M, 0.0, 0.0)


def take_second_view(sim: SimScene, cfg: TrialConfig, seed: int, scene: Mapping[str, Any], uncertain: Sequence[str],
                     folder: Path | None = None, rel: str | None = None) -> SecondView:
    """Render and perceive the second view of ``sim`` (as observed: call before any arm moves) and
    fuse it into ``scene`` (the first view's perceived scene)."""
    t0 = time.perf_counter()
    first_depth_m = sim.obs.depth_m  # the first view's depth (the look below renders a frame of its own)
    offset = camera_offset(scene, uncertain)
    view = look(sim, cfg, seed, None if folder is None else folder / IMAGE_NAME,
                None if rel is None else f"{rel}/{IMAGE_NAME}", offset)
    always = cfg.second_view_when == "always"  # the look for hidden fruits (module docstring)
    fusion = fuse_views(scene, view.graph, second_relations="added" if always else "all",
                        add_classes=ALWAYS_ADDS if always else None)
    fused = fusion.scene
    replaced: list[tuple[int, int]] = []
    if always:
        # one fruit seen twice: the first view's detection stood at its occluder's depth (duplicates.py);
        # the added one, whose depth the second camera measured, takes its place
        replaced = seen_twice(fused["objects"], [n for _, n in fusion.added])
        gone = {g for g, _ in replaced}
        fused["objects"][:] = [o for o in fused["objects"] if int(o["id"]) not in gone]
        fused["relations"][:] = [r for r in fused["relations"] if r["subject"] not in gone and r["object"] not in gone]
        # what hides an added fruit from the first pose, in the first view's own depth (occluded.py)
        first_depth = DepthView.from_camera(first_depth_m, scene["camera"])
        have = {(r["subject"], r["predicate"], r["object"]) for r in fused["relations"]}
        objects = fused["objects"]
        for extra in first_view_occluded(objects, [str(o["class"]) for o in objects], first_depth,
                                         [n for _, n in fusion.added]):
            if (extra["subject"], extra["predicate"], extra["object"]) not in have:
                fused["relations"].append(extra)
        new_ids = {n for _, n in fusion.added}
        for o in objects:  # then its box: what the first camera sees of it (visible.py)
            if int(o["id"]) in new_ids and "depth" in o:
                box = first_view_box(o["bbox"], float(o["depth"]), first_depth)
                if box is not None:
                    o["bbox"] = box
    # an added object's gt_id names the second view's ground truth: name the first view's instead
    # (the reference's), by the simulated part behind it; none when the first view did not see it
    first_gt = {int(o["sim_part"]): int(o["id"]) for o in sim.graph["objects"]}
    added = {n for _, n in fusion.added}
    for o in fused["objects"]:
        if int(o["id"]) in added:
            part = o.get("sim_part")
            o.pop("gt_id", None)
            if part is not None and int(part) in first_gt:
                o["gt_id"] = first_gt[int(part)]
    admitted = build_facts(scene_from_json(dict(fused), str(fused["scene_id"])),
                           AdmissionConfig(cfg.tau_det, cfg.effective_k_rel))
    real = frozenset(int(o["id"]) for o in fused["objects"] if o.get("sim_part") is not None)
    return SecondView(view, fusion, admitted, real, time.perf_counter() - t0, tuple(replaced))


__all__ = ["ALWAYS_ADDS", "IMAGE_NAME", "OFFSET_M", "WHEN", "SecondView", "camera_offset", "take_second_view"]
