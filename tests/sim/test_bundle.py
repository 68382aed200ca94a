"""Bundles: round trip, determinism (same seed => identical GT and images), bad input."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from agrilogic.errors import InputError
from agrilogic.sim.bundle import FILES, generate_scene, read_bundle, write_bundle


def _write(seed: int, out: Path) -> None:
    sim = generate_scene(seed, "ripe_leaf_occluded", 320, 180)
    try:
        write_bundle(sim, out)
    finally:
        sim.close()


def test_same_seed_gives_identical_ground_truth_and_images(tmp_path: Path) -> None:
    _write(5, tmp_path / "a")
    _write(5, tmp_path / "b")
    for name in FILES:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    a = read_bundle(tmp_path / "a")
    assert a.scene["scene_id"] == "sim-000005" and a.gt["task"] == "harvest"
    assert a.depth_m.dtype == np.float32 and a.seg.shape == (180, 320)
    ids = {o["id"] for o in a.scene["objects"]}
    assert set(np.unique(a.seg)) - {0} <= ids


def test_missing_and_broken_bundles_raise_input_error(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="not a scene bundle"):
        read_bundle(tmp_path / "nope")
    _write(6, tmp_path / "c")
    (tmp_path / "c" / "gt.json").write_text("{broken")
    with pytest.raises(InputError, match="invalid JSON"):
        read_bundle(tmp_path / "c")
    (tmp_path / "c" / "gt.json").write_text(json.dumps({}))
    (tmp_path / "c" / "depth.npy").unlink()
    with pytest.raises(InputError, match="missing"):
        read_bundle(tmp_path / "c")


def test_a_bundle_scene_declares_itself_ground_truth_and_plans_to_its_label(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Issue #29: seed 42's 373 relations all score 1.0; the paper's K_rel = 100 cut occluded(42, 43)
    among equal scores, and planning on the bundle's own ground truth answered cooperation no.
    The plan reaches the label's task, target and the cooperation its FACTs state (Eq. 31, the label's
    ``cooperation_occlusion``); the label's ``cooperation`` under the ``access`` rule adds a ray test
    that no FACT states (docs/sim.md), so it is not what a plan on FACTs can reach."""
    from agrilogic.cli import main
    from agrilogic.scene import load_scene

    sim = generate_scene(42, "ripe_leaf_occluded")
    try:
        assert "ground_truth" not in sim.graph  # in memory (what a campaign perturbs) it is not marked
        write_bundle(sim, tmp_path / "b42")
    finally:
        sim.close()
    path = tmp_path / "b42" / "scene.json"
    scene = json.loads(path.read_text())
    assert scene["ground_truth"] is True and len(scene["relations"]) > 100
    assert load_scene(path).ground_truth
    label = json.loads((tmp_path / "b42" / "gt.json").read_text())
    for planner in ("rules", "asp"):
        capsys.readouterr()
        assert main(["plan", str(path), "--planner", planner, "--json"]) == 0
        plan = json.loads(capsys.readouterr().out)["plan"]
        assert (plan["task"], plan["target_id"], plan["cooperation"]) == (
            label["task"], label["target_id"], label["cooperation_occlusion"]), planner
        assert plan["cooperation"] is True, planner  # occluded(target, leaf) survived the gates


def test_a_variant_with_no_room_for_the_planted_truss_is_skipped_not_an_error() -> None:
    """ripe_leaf_occluded seed 182: variant 0's row leaves no room for the planted ripe fruit;
    ``sim scene --seed 182`` stopped with "densities: no room left ..." (exit 2) before. The
    label search skips that draw and keeps variant 1; with no other variant to draw the
    generator says which draws could not be planted."""
    from agrilogic.sim.canopy import UnplantableDraw

    sim = generate_scene(182, "ripe_leaf_occluded", 160, 90)
    try:
        assert sim.canopy.variant == 1 and sim.labels["matches_scenario"] is True
    finally:
        sim.close()
    with pytest.raises(UnplantableDraw, match=r"^ripe_leaf_occluded seed 182: none of the 1 "):
        generate_scene(182, "ripe_leaf_occluded", 160, 90, max_variants=1)
