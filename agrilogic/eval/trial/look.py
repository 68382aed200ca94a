"""The robot's own look after a push, under the trial's perception (``--loop closed --perception sgg``).

The closed loop (:mod:`agrilogic.sim.push_loop`) renders the scene again after every push while
the pushing arm holds. With ground truth the simulator's access rays decide whether the view is
clear. Under a perception model :class:`PerceivedLook` decides instead, from what the robot sees:
the model runs on the NEW frame (its image and depth, :mod:`agrilogic.eval.trial.observe_view`),
the new scene graph is put under the trial scene's ids (objects matched by class and 3-D position,
:func:`perception.views.fuse.align_view`), and the view is clear when the target is matched to a
detected fruit and the rules find no flexible occluder of it on the new FACTs
(``flexible_occluder/2`` of asp/domain.lp: no Python copy of the rule). No match means not seen,
so not clear. The leaves it sees on the target (strongest ``occluded`` score first) are what a
revision pushes, and a revision is screened on the new scene graph (with the trial scene's
objects it did not see, :func:`perception.views.fuse.with_unseen`). The simulator's measurement
(visible fraction, access rays) is recorded beside it, in the same push record.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from agrilogic.eval.records.log import flexible_occluders
from agrilogic.eval.trial.observe_view import perceive_view
from agrilogic.eval.trial.spec import TrialConfig
from agrilogic.facts import build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.scene import scene_from_json
from agrilogic.sim.ground_truth import GroundTruthGraph
from agrilogic.sim.push_loop import Seen
from agrilogic.sim.render import Observation
from agrilogic.solver.ruleset import RuleSet
from perception.views.fuse import align_view, with_unseen


class PerceivedLook:
    """The look after push ``k`` (a :class:`agrilogic.sim.push_loop.Looker`) under ``cfg.perception``.

    Args:
        cfg: the trial's configuration (perception, relation source, gates).
        seed: the trial's seed (the error model draws from it).
        scene: the scene the plan was made on (its ids are the plan's).
        target_id: the plan's target, in ``scene``'s ids.
        rules: the trial's rules (``flexible_occluder/2``).
        folder: where each look's image is written (``look-LABEL-K.png``), or None (a temporary file).
        label: the planner's label; ``rel``: how the record names ``folder``.
    """

    def __init__(self, cfg: TrialConfig, seed: int, scene: Mapping[str, Any], target_id: int, rules: RuleSet,
                 folder: Path | None = None, label: str = "plan", rel: str | None = None) -> None:
        self.cfg, self.seed, self.scene, self.target = cfg, seed, scene, int(target_id)
        self.rules, self.folder, self.label, self.rel = rules, folder, label, rel
        self.known = {int(o["id"]) for o in scene["objects"]}

    def __call__(self, obs: Observation, graph: GroundTruthGraph, push: int) -> Seen:
        name = f"look-{self.label}-{push + 1}.png"
        path = None if self.folder is None else self.folder / name
        rel = None if self.rel is None else f"{self.rel}/{name}"
        view = perceive_view(self.cfg, self.seed, obs, graph, path, rel)
        aligned, matches = align_view(self.scene, view.graph)
        hit = next(((d, j) for j, (i, d) in matches.items() if i == self.target), None)
        facts = build_facts(scene_from_json(aligned, str(aligned.get("scene_id", "look"))),
                            AdmissionConfig(self.cfg.tau_det, self.cfg.effective_k_rel))
        score = {(int(r["subject"]), int(r["object"])): float(r.get("score", 1.0))
                 for r in aligned["relations"] if r["predicate"] == "occluded"}
        occluders = sorted((j for i, j in flexible_occluders(list(facts.atoms()), self.rules) if i == self.target),
                           key=lambda j: (-score.get((self.target, j), 0.0), j))
        clear = hit is not None and not occluders
        record = {**view.to_json(), "target_seen": hit is not None,
                  "target_match_m": None if hit is None else round(hit[0], 4),
                  "flexible_occluders": occluders, "clear": clear}
        fused = with_unseen(aligned, self.scene)  # the scene a revision is screened on, in the plan's ids
        return Seen(clear, tuple(j for j in occluders if j in self.known),
                    scene_from_json(fused, str(fused.get("scene_id", "look"))), record)


__all__ = ["PerceivedLook"]
