"""The robot's look after a push under a scene-graph model (agrilogic/eval/trial/look.py): the model
sees the NEW frame, and its verdict, not the simulator's, decides whether the loop goes on."""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")
pytest.importorskip("pinocchio")
pytest.importorskip("ompl")

import agrilogic.eval.trial.observe_view as observe_view  # noqa: E402
from agrilogic.eval.trial.look import PerceivedLook  # noqa: E402
from agrilogic.eval.trial.spec import GT_K_REL, TrialConfig  # noqa: E402
from agrilogic.facts import build_facts  # noqa: E402
from agrilogic.gates import AdmissionConfig  # noqa: E402
from agrilogic.plan import Action, Plan  # noqa: E402
from agrilogic.scene import scene_from_json  # noqa: E402
from agrilogic.sim.bundle import build_scene  # noqa: E402
from agrilogic.sim.execute import execute_plan  # noqa: E402
from agrilogic.sim.push_loop import LoopConfig  # noqa: E402
from agrilogic.sim.revise import ClingoReviser, revision_verifier  # noqa: E402
from agrilogic.sim.robot_plan import Arms, load_arms  # noqa: E402
from agrilogic.solver.ruleset import RuleSet  # noqa: E402

CORE_OBJECT = ("id", "class", "bbox", "score", "attributes")


@pytest.fixture(scope="module")
def arms() -> Arms:
    return load_arms(None, seed=0)


class FakeModel:
    """Stands in for the scene-graph model: it reads the image it is given (what the test checks)
    and answers with the scene graph of the frame last rendered (a perfect model), or without any
    fruit (``blind``: a model that misses the target)."""

    def __init__(self, frames: list[tuple[Any, Any]], blind: bool = False) -> None:
        self.frames, self.blind, self.seen = frames, blind, []

    def scene(self, image_path: Any, scene_id: str | None = None) -> dict[str, Any]:
        from PIL import Image

        self.seen.append(np.asarray(Image.open(io.BytesIO(Path(image_path).read_bytes())).convert("RGB")))
        _, graph = self.frames[-1]
        objects = [{k: o[k] for k in CORE_OBJECT if k in o} for o in graph["objects"]
                   if not (self.blind and o["class"] == "fruit")]
        ids = {o["id"] for o in objects}
        rel = [dict(r) for r in graph["relations"] if r["subject"] in ids and r["object"] in ids]
        return {"scene_id": scene_id, "objects": objects, "relations": rel}


def _run(arms: Arms, monkeypatch: pytest.MonkeyPatch, blind: bool = False) -> tuple[Any, FakeModel, Any, Any]:
    # ripe_leaf_occluded seed 5: the gate's push carries the leaf 0.12 m and clears 9 of 9 access rays
    sim = build_scene(5, "ripe_leaf_occluded", 320, 180, arms="robot", robot=arms.mjcf)
    frames: list[tuple[Any, Any]] = []
    reobserve = sim.reobserve

    def recording(*args: Any) -> Any:
        out = reobserve(*args)
        frames.append(out)
        return out

    model = FakeModel(frames, blind)
    monkeypatch.setattr(observe_view, "sgg_predictor", lambda *_: model)
    monkeypatch.setattr(sim, "reobserve", recording)
    first = sim.obs.rgb.copy()
    try:
        lab = sim.labels
        target = int(lab["target_id"])
        plan = Plan("harvest", target, True, (Action("push", "secondary", lab["flexible_occluders"][0]),
                                              Action("approach", "primary", target)))
        facts = build_facts(scene_from_json(sim.graph, "s"), AdmissionConfig(k_rel=GT_K_REL))
        cfg = TrialConfig(perception="sgg", width=320, height=180, k_rel=GT_K_REL)
        look = PerceivedLook(cfg, 5, sim.graph, target, RuleSet.load())
        loop = LoopConfig("closed", 2, ClingoReviser(revision_verifier((), (), 2), facts, plan), look=look)
        out = execute_plan(sim, plan, gate=arms.gate, loop=loop)
    finally:
        sim.close()
    return out, model, first, frames


def test_the_look_under_sgg_runs_the_model_on_the_new_frame(arms: Arms, monkeypatch: pytest.MonkeyPatch) -> None:
    out, model, first, frames = _run(arms, monkeypatch)
    assert len(model.seen) == len(out.pushes) == 1 and len(frames) == 1
    assert np.array_equal(model.seen[0], frames[0][0].rgb)  # the frame rendered after the push
    assert not np.array_equal(model.seen[0], first)  # not the image the plan was made on
    seen = out.pushes[0]["seen"]
    assert seen["source"] == "model" and seen["target_seen"] is True and seen["clear"] is True
    assert seen["flexible_occluders"] == [] and out.pushes[0]["clear_after"] is True  # robot and simulator agree
    assert out.loop["end"] == "clear" and [a.primitive for a in out.actions] == ["push", "approach"]
    assert out.loop["look"] == "robot" and out.loop["looks_agreeing_with_simulator"] == 1


def test_the_robots_verdict_decides_not_the_simulators(arms: Arms, monkeypatch: pytest.MonkeyPatch) -> None:
    """The model misses the fruit after the push: not seen is not clear, so the loop does not
    approach although the simulator's access rays are clear."""
    out, _, _, _ = _run(arms, monkeypatch, blind=True)
    p = out.pushes[0]
    assert p["clear_after"] is True  # the simulator's measurement
    assert p["seen"]["target_seen"] is False and p["seen"]["clear"] is False  # the robot's look
    assert out.loop["end"] != "clear" and out.loop["revisions"]
    assert out.loop["looks_agreeing_with_simulator"] < len(out.pushes)
    assert "approach" not in [a.primitive for a in out.actions] and not out.success
