"""benchmarks/pixel_classes.py: pixel counts by class, training without frames."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import pixel_classes as pc  # noqa: E402


def test_the_confusion_counts_each_pixel_once_by_true_and_predicted_class() -> None:
    truth = np.array([[0, 4, 4], [1, 6, 6]])
    predicted = np.array([[0, 4, 5], [6, 6, 1]])
    m = pc.confusion(truth, predicted)
    assert m.shape == (7, 7) and m.sum() == 6
    assert m[4, 4] == 1 and m[4, 5] == 1 and m[1, 6] == 1 and m[6, 6] == 1 and m[6, 1] == 1 and m[0, 0] == 1


def test_training_without_frames_is_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("torch")
    assert pc.train(tmp_path, tmp_path / "m.pt", 10) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no frames" in err[0] and not (tmp_path / "m.pt").exists()
