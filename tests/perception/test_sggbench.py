"""SGG-Benchmark custom_prediction.json: the resize frame, the gates, round trip."""

from __future__ import annotations

import json

import numpy as np
import pytest

from agrilogic.errors import InputError
from agrilogic.gates import AdmissionConfig
from agrilogic.scene import scene_from_json
from perception.data.sggbench import read_custom_prediction, resized_size, write_custom_prediction
from perception.data.synthetic import draw_canopy


def test_sgg_benchmark_predictions_round_trip_and_gates(tmp_path):
    assert resized_size(1280, 720) == (999, 562)  # maskrcnn-benchmark's rounding, exactly
    assert resized_size(640, 640) == (600, 600)
    raw = draw_canopy(5)[1]
    raw["objects"][0]["score"] = 0.01  # below tau_det: the gate drops it and its relations
    for k, r in enumerate(raw["relations"]):
        r["score"] = round(0.9 - 0.01 * k, 4)
    scene = scene_from_json(raw)
    write_custom_prediction([scene], tmp_path)
    pred = json.loads((tmp_path / "custom_prediction.json").read_text())["0"]
    # 160x120 is seen as 800x600: boxes are written in that frame, sorted by score.
    assert pred["bbox"][0] == pytest.approx([v * 5 for v in scene.objects[1].bbox_px])
    assert pred["bbox_scores"][-1] == 0.01
    (back,) = read_custom_prediction(tmp_path / "custom_prediction.json", tmp_path / "custom_data_info.json",
                                     image_size=(160, 120), gates=AdmissionConfig(tau_det=0.05, k_rel=100))
    assert len(back.objects) == len(scene.objects) - 1
    kept_ids = {o.id for o in scene.objects[1:]}
    expected = [o for o in scene.objects if o.id in kept_ids]
    np.testing.assert_allclose(sorted(o.bbox_px for o in back.objects), sorted(o.bbox_px for o in expected),
                               atol=0.5)
    n_rel = sum(1 for r in scene.relations if r.subject in kept_ids and r.object in kept_ids)
    assert len(back.relations) <= n_rel
    (top,) = read_custom_prediction(tmp_path / "custom_prediction.json", tmp_path / "custom_data_info.json",
                                    image_size=(160, 120), gates=AdmissionConfig(k_rel=3))
    assert len(top.relations) == 3
    with pytest.raises(InputError, match="image size"):
        read_custom_prediction(tmp_path / "custom_prediction.json", tmp_path / "custom_data_info.json")
