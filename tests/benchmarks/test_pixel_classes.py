"""benchmarks/pixel_classes.py: the classifier's inputs, its pixel counts, training without frames."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import pixel_classes as pc  # noqa: E402

FX = 462.87
H, W = 120, 200


def test_features_have_six_channels_and_a_flat_depth_has_no_slope() -> None:
    pytest.importorskip("torch")
    rgb = np.full((H, W, 3), 128, dtype=np.uint8)
    depth = np.full((H, W), 0.5)
    depth[:, :20] = 0.0
    x = pc.pixel_features(rgb, depth, FX).numpy()
    assert x.shape == (6, H, W)
    assert np.allclose(x[3:5, :, 22:-1], 0.0) and x[5, 0, 0] == 0.0 and x[5, 0, 50] == 1.0


def test_the_confusion_counts_each_pixel_once_by_true_and_predicted_class() -> None:
    truth = np.array([[0, 4, 4], [1, 6, 6]])
    predicted = np.array([[0, 4, 5], [6, 6, 1]])
    m = pc.confusion(truth, predicted)
    assert m.shape == (7, 7) and m.sum() == 6
    assert m[4, 4] == 1 and m[4, 5] == 1 and m[1, 6] == 1 and m[6, 6] == 1 and m[6, 1] == 1 and m[0, 0] == 1


def test_the_network_labels_every_pixel_with_a_class_distribution() -> None:
    pytest.importorskip("torch")
    net = pc.pixel_net().eval()
    probs = pc.class_probs(net, np.zeros((H, W, 3), dtype=np.uint8), np.full((H, W), 0.5), FX)
    assert probs.shape == (len(pc.CLASSES), H, W) and np.allclose(probs.sum(axis=0), 1.0, atol=1e-5)


def test_training_without_frames_is_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("torch")
    assert pc.train(tmp_path, tmp_path / "m.pt", 10) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no frames" in err[0] and not (tmp_path / "m.pt").exists()
