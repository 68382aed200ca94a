"""A second view when unsure (agrilogic/eval/trial/second_view.py and observe_view.py): the camera moves,
the scene is rendered again and perceived, the graphs are fused and the planner plans on the fused FACTs."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("mujoco")

from hand_canopy import hand_scene  # noqa: E402 (registered by tests/conftest.py)

import agrilogic.eval.trial.decide as decide_module  # noqa: E402
import agrilogic.eval.trial.run as run_module  # noqa: E402
from agrilogic.confidence import ConfidenceOutcome  # noqa: E402
from agrilogic.eval.records.log import record_from_json, record_validator  # noqa: E402
from agrilogic.eval.trial.observe_view import render_view  # noqa: E402
from agrilogic.eval.trial.run import run_trial  # noqa: E402
from agrilogic.eval.trial.second_view import IMAGE_NAME, OFFSET_M, camera_offset, take_second_view  # noqa: E402
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig, TrialSpec  # noqa: E402
from agrilogic.sim.bundle import scene_from_canopy  # noqa: E402
from perception.views.fuse import moved_object  # noqa: E402


def _boxed(u_target: float, u_leaf: float) -> dict[str, Any]:
    return {"objects": [{"id": 1, "class": "fruit", "bbox": [u_target - 5, 10, u_target + 5, 20]},
                        {"id": 2, "class": "leaf", "bbox": [u_leaf - 8, 8, u_leaf + 8, 22]}]}


def test_the_camera_moves_towards_the_targets_side_of_the_uncertain_leaf() -> None:
    assert camera_offset(_boxed(100, 80), ["rel(1,occluded,2)"]) == (OFFSET_M, 0.0, 0.0)
    assert camera_offset(_boxed(60, 80), ["rel(1,occluded,2)"]) == (-OFFSET_M, 0.0, 0.0)
    assert camera_offset(_boxed(60, 80), []) == (OFFSET_M, 0.0, 0.0)


def test_an_offset_view_is_rendered_from_the_moved_camera_which_is_put_back() -> None:
    sim = scene_from_canopy(hand_scene("leaf"), 160, 90)
    try:
        t0 = np.asarray(sim.graph["camera"]["T_base_camera"])
        obs, graph = render_view(sim, (0.1, 0.0, 0.0))
        t1 = np.asarray(graph["camera"]["T_base_camera"])
        assert np.allclose(t1[:3, :3], t0[:3, :3], atol=1e-6)
        assert np.allclose(t1[:3, 3], t0[:3, 3] + 0.1 * t0[:3, 0], atol=1e-5)  # 0.1 m along the image x axis
        assert not np.array_equal(obs.rgb, sim.obs.rgb)
        assert np.allclose(sim.renderer.T_base_camera(sim.data), t0, atol=1e-5)  # the camera is back
        again, _ = render_view(sim)
        assert np.array_equal(again.rgb, sim.obs.rgb)
    finally:
        sim.close()


def test_a_withheld_decision_takes_a_second_view_and_plans_on_the_fused_scene(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The first confidence check is made to withhold the plan; the second view is then taken,
    fused and planned on, and the record says so (a record that validates and reads back)."""
    real = decide_module.assess
    calls: list[Any] = []

    def withhold_once(mode: str, planner: str, rules: Any, facts: Any, plan: Any, feasible: bool,
                      written: Any = None) -> Any:
        calls.append(facts)
        if len(calls) == 1 and plan is not None:
            return ConfidenceOutcome(mode, "standard", "re-observe", ("rel(0,occluded,1)",), plan.to_json())
        return real(mode, planner, rules, facts, plan, feasible, written)

    monkeypatch.setattr(decide_module, "assess", withhold_once)
    cfg = TrialConfig(perception="noise:mild", arms="proxy", width=160, height=90, confidence="reobserve",
                      second_view=True)
    (r,) = run_trial(TrialSpec(0, "t0000", 7, "ripe_leaf_occluded"), cfg, [PlannerSpec("rules")], tmp_path)
    record_validator()(r)
    record_from_json(r)
    sv = r["second_view"]
    assert len(calls) == 2  # planned again, on the fused FACTs
    assert sv["first"]["outcome"] == "re-observe" and sv["outcome"] == r["confidence"]["outcome"]
    assert abs(sv["offset_m"][0]) == OFFSET_M and sv["source"] == "error_model"
    assert sv["image"] is None and not (tmp_path / "trials" / "t0000" / IMAGE_NAME).exists()  # noise: no image
    fused_ids = {o["id"] for o in r["scene"]["predicted"]["objects"]}
    assert {m["first"] for m in sv["fusion"]["matched"]} <= fused_ids
    assert {a["fused"] for a in sv["fusion"]["added"]} <= fused_ids
    assert "second_view" in r["timing"]["modules"]
    assert TrialConfig(second_view=False).to_json() == TrialConfig().to_json()
    assert TrialConfig(second_view=True).to_json()["second_view"] is True


def test_always_looks_twice_before_deciding_and_plans_once_on_the_fused_scene(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """``--second-view always``: no confidence check, one decision, made on the fused scene; the record
    validates and says no first check ran."""
    seen: list[int] = []
    real_decide = run_module.decide

    def counting(pspec: Any, cfg: Any, seed: int, admitted: Any, *rest: Any, **kw: Any) -> Any:
        seen.append(len(admitted.object_ids))
        return real_decide(pspec, cfg, seed, admitted, *rest, **kw)

    monkeypatch.setattr(run_module, "decide", counting)
    cfg = TrialConfig(perception="noise:mild", arms="proxy", width=160, height=90, second_view=True,
                      second_view_when="always")
    (r,) = run_trial(TrialSpec(0, "t0000", 7, "ripe_leaf_occluded"), cfg, [PlannerSpec("rules")], tmp_path)
    record_validator()(r)
    record_from_json(r)
    sv = r["second_view"]
    assert len(seen) == 1  # one decision, not two
    assert seen[0] == len(r["scene"]["predicted"]["objects"])  # ... on the fused scene's objects
    assert sv["first"] is None and sv["offset_m"] == [OFFSET_M, 0.0, 0.0]
    assert "second_view" in r["timing"]["modules"]


def test_always_gives_a_fruit_only_the_second_view_saw_the_first_cameras_visible_box() -> None:
    """The hand canopy's fruit, 57 % visible behind the leaf, left out of the first view's graph: the second
    view finds it, and the fused scene boxes it as the first camera sees it (the ground truth's box of the
    first view), not as the second camera's box carried into the first image, and keeps its leaf."""
    sim = scene_from_canopy(hand_scene("leaf"), 160, 90)
    try:
        truth: dict[str, Any] = json.loads(json.dumps(sim.graph))
        fruit = next(o for o in truth["objects"] if o["class"] == "fruit")
        first = {**truth, "objects": [o for o in truth["objects"] if o["class"] != "fruit"],
                 "relations": [r for r in truth["relations"] if fruit["id"] not in (r["subject"], r["object"])]}
        cfg = TrialConfig(perception="gt", arms="proxy", width=160, height=90, second_view=True,
                          second_view_when="always")
        sv = take_second_view(sim, cfg, 0, first, [])
    finally:
        sim.close()
    second: dict[str, Any] = json.loads(json.dumps(sv.view.graph))
    seen = next(o for o in second["objects"] if o["class"] == "fruit")
    carried = moved_object(seen, second["camera"], truth["camera"])
    assert carried is not None
    ((_, fused_id),) = sv.fusion.added
    added = next(o for o in sv.scene["objects"] if o["id"] == fused_id)
    assert added["bbox"] == [float(v) for v in fruit["bbox"]] != carried["bbox"]
    leaf = next(o["id"] for o in sv.scene["objects"] if o["class"] == "leaf")
    assert {"subject": fused_id, "predicate": "occluded", "object": leaf} in [
        {k: r[k] for k in ("subject", "predicate", "object")} for r in sv.scene["relations"]]


def test_always_keeps_one_fruit_where_the_first_view_boxed_it_at_its_leafs_depth() -> None:
    """The hand canopy's fruit (0.57 m), 57 % visible behind the leaf (0.50 m), as a first view that measured
    it on the leaf: its depth and centre the leaf's, no `occluded`. The second view sees it at its own depth,
    7 cm away, so the fusion adds it again; the added one takes the first one's place and gets the leaf."""
    sim = scene_from_canopy(hand_scene("leaf"), 160, 90)
    try:
        truth: dict[str, Any] = json.loads(json.dumps(sim.graph))
        fruit = next(o for o in truth["objects"] if o["class"] == "fruit")
        leaf = next(o for o in truth["objects"] if o["class"] == "leaf")
        scale = float(leaf["depth"]) / float(fruit["depth"])
        on_leaf = {**fruit, "depth": leaf["depth"], "center_3d": [float(v) * scale for v in fruit["center_3d"]]}
        first = {**truth, "objects": [on_leaf if o["id"] == fruit["id"] else o for o in truth["objects"]],
                 "relations": [r for r in truth["relations"]
                               if {r["subject"], r["object"]} != {fruit["id"], leaf["id"]}]}
        cfg = TrialConfig(perception="gt", arms="proxy", width=160, height=90, second_view=True,
                          second_view_when="always")
        sv = take_second_view(sim, cfg, 0, first, [])
    finally:
        sim.close()
    ((_, fused_id),) = sv.fusion.added
    assert sv.replaced == ((fruit["id"], fused_id),)
    fruits = [o["id"] for o in sv.scene["objects"] if o["class"] == "fruit"]
    assert fruits == [fused_id]
    rels = [(r["subject"], r["predicate"], r["object"]) for r in sv.scene["relations"]]
    assert (fused_id, "occluded", leaf["id"]) in rels and all(fruit["id"] not in (s, o) for s, _, o in rels)
    assert sv.to_json()["fusion"]["replaced"] == [{"first": fruit["id"], "fused": fused_id}]
