"""Prediction: an image becomes a valid core scene through the gates; the three protocols run."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from agrilogic.errors import InputError  # noqa: E402
from agrilogic.gates import AdmissionConfig  # noqa: E402
from agrilogic.scene import scene_from_json  # noqa: E402
from perception.data.scenes import load_samples  # noqa: E402
from perception.data.synthetic import CanopySpec, write_canopies  # noqa: E402
from perception.evaluate import evaluate  # noqa: E402
from perception.model.evaluation import evaluate_model  # noqa: E402
from perception.model.predict import Predictor, load_model  # noqa: E402
from perception.model.train import small_config, train  # noqa: E402
from perception.model.weights import load_weights  # noqa: E402


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("predict")
    write_canopies(root / "data", range(2), CanopySpec(width=128, height=96))
    cfg = small_config("p", str(root / "data"), steps=1, min_size=96, max_size=128, out_dir=str(root / "run"),
                       train_split=None, batch_size=1, warmup=0, device="cpu")
    train(cfg, progress=False)
    return root


def test_predict_gives_a_valid_core_scene(run):
    model, meta = load_model(run / "run")
    predictor = Predictor(model, AdmissionConfig(tau_det=0.05, k_rel=5), name="p")
    image = sorted((run / "data").glob("*.png"))[0]
    scene = predictor.scene(image)
    checked = scene_from_json(json.loads(json.dumps(scene)))
    assert checked.extras["image"] == str(image)
    assert len(checked.relations) <= 5
    assert all(o.score >= 0.05 for o in checked.objects)
    assert all(not o.attributes or o.cls == "fruit" for o in checked.objects)
    pairs = [(r.subject, r.object) for r in checked.relations]
    assert len(pairs) == len(set(pairs))  # one predicate per ordered pair (Eq. 20)
    assert scene["perception"]["gates"] == {"tau_det": 0.05, "k_rel": 5}


def test_predcls_sgcls_sgdet_run_and_evaluate(run):
    model, _ = load_model(run / "run")
    samples = load_samples(run / "data")
    bias = model.relation.freq.weight.detach().numpy().reshape(4, 4, 5)
    result = evaluate_model(Predictor(model), samples, bias=bias)
    by_mode = {r.mode: r for r in result.reports}
    assert set(by_mode) == {"predcls", "sgcls", "sgdet"}
    assert by_mode["predcls"].object_accuracy == 1.0  # GT labels are given
    assert 0.0 <= by_mode["sgdet"].relations.recall[50] <= 1.0
    assert {r.mode for r in result.baseline} == {"predcls", "sgcls", "sgdet"}
    assert json.dumps(result.to_json())
    with pytest.raises(InputError, match="needs the ground-truth boxes"):
        model.predict([torch.zeros(3, 96, 128)], "predcls")
    assert evaluate([], [], "sgdet").num_images == 0


def test_user_weights_load_and_bad_weights_fail(run, tmp_path):
    model, _ = load_model(run / "run")
    torch.save(model.detector.state_dict(), tmp_path / "detector.pt")
    assert load_weights(model, tmp_path / "detector.pt") == len(model.detector.state_dict())
    torch.save({"nothing": torch.zeros(3)}, tmp_path / "bad.pt")
    with pytest.raises(InputError, match="no tensor"):
        load_weights(model, tmp_path / "bad.pt")
    with pytest.raises(InputError, match="not a model folder"):
        load_model(tmp_path)
    np.testing.assert_equal(Path(run / "run" / "checkpoint.pt").exists(), True)


def test_relation_candidates_are_capped(run):
    from dataclasses import replace

    model, _ = load_model(run / "run")
    model.config = replace(model.config, rel_candidates=3)
    image = torch.rand(3, 96, 128)
    out = model.predict([image], "sgdet")[0]
    assert len(out["pairs"]) <= 3 and out["rel_scores"].shape == (len(out["pairs"]), 4)


def test_gated_pairs_change_nothing_the_gate_admits(run, monkeypatch):
    """Relations scored only between objects at or above tau_det (Predictor.raw(gated=True)): fewer
    pairs reach the head, and the admitted scene is the one of the full prediction."""
    model, _ = load_model(run / "run")
    images = sorted((run / "data").glob("*.png"))
    from perception.model.tensors import load_image

    for image in images:
        full = model.predict([load_image(image)], "sgdet")[0]
        if len(full["scores"]) < 4:
            continue
        tau = float(np.median(full["scores"]))  # about half the objects below the node gate
        predictor = Predictor(model, AdmissionConfig(tau_det=tau, k_rel=10_000), name="p")
        gated = predictor.raw(load_image(image), "sgdet", gated=True)
        scores = gated["scores"]
        assert 0 < len(gated["pairs"]) < len(full["pairs"])
        assert all(scores[i] >= tau - 1e-5 and scores[j] >= tau - 1e-5 for i, j in gated["pairs"])
        fast = predictor.scene(image)
        monkeypatch.setattr(Predictor, "raw", lambda self, im, mode="sgdet", gt=None, gated=False, real=Predictor.raw:
                            real(self, im, mode, gt, False))
        slow = predictor.scene(image)
        monkeypatch.undo()
        fast.pop("perception"), slow.pop("perception")
        assert fast == slow and fast["relations"]
        return
    pytest.skip("no image with four detections")
