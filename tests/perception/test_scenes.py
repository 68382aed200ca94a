"""Dataset loading (scene folders, sim bundles) and the split by scene."""

from __future__ import annotations

import json

import pytest

from agrilogic.errors import InputError
from perception.data.scenes import detect_format, load_samples, split_by_scene
from perception.data.synthetic import CanopySpec, draw_canopy, write_canopies


def test_scene_folder_and_splits(tmp_path):
    write_canopies(tmp_path, range(20), CanopySpec(width=48, height=36))
    samples = load_samples(tmp_path)
    assert len(samples) == 20 and all(s.image.exists() for s in samples)
    splits = split_by_scene(samples)
    ids = [{s.scene.scene_id for s in splits[k]} for k in ("train", "val", "test")]
    assert sum(map(len, ids)) == 20 and not (ids[0] & ids[1] or ids[0] & ids[2] or ids[1] & ids[2])
    again = split_by_scene(samples[:10])  # a scene keeps its split whatever else is in the set
    assert {s.scene.scene_id for s in again["test"]} <= ids[2]
    assert [s.scene.scene_id for s in load_samples(tmp_path, split="test")] == sorted(ids[2])
    assert detect_format(tmp_path) == "scenes"
    with pytest.raises(InputError, match="unknown split"):
        load_samples(tmp_path, split="holdout")


def test_sim_bundles_and_missing_image_key(tmp_path):
    img, scene = draw_canopy(0, CanopySpec(width=48, height=36))
    bundle = tmp_path / "bundles" / "s0"
    bundle.mkdir(parents=True)
    img.save(bundle / "rgb.png")
    (bundle / "scene.json").write_text(json.dumps(scene))
    (sample,) = load_samples(tmp_path / "bundles")
    assert sample.image == bundle / "rgb.png"
    (tmp_path / "flat").mkdir()
    (tmp_path / "flat" / "a.json").write_text(json.dumps(scene))
    with pytest.raises(InputError, match="needs an 'image' key"):
        load_samples(tmp_path / "flat")
