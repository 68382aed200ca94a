"""Samples as tensors: images in [0, 1] (C, H, W) and targets with 1-based labels."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from perception.data.scenes import Sample
from perception.graph import GroundTruth, Vocab, default_vocab, ground_truth
from perception.image_io import read_rgb


def load_image(path: str | Path) -> torch.Tensor:
    """An RGB image file as a float tensor (3, H, W) in [0, 1], its size checked from the header first.

    Raises:
        InputError: the file is missing, not an image, or larger than :mod:`perception.image_io`'s bounds.
    """
    return image_tensor(read_rgb(Path(path)))


def image_tensor(rgb: np.ndarray) -> torch.Tensor:
    """An (H, W, 3) uint8 RGB array as the float tensor (3, H, W) in [0, 1] the model takes."""
    arr = np.asarray(rgb).astype(np.float32) / 255.0
    return torch.from_numpy(arr).permute(2, 0, 1).contiguous()


def target(gt: GroundTruth) -> dict[str, torch.Tensor]:
    """boxes (N, 4) float, labels (N,) 1-based, colours (N,) (-1 none), relations (M, 3)."""
    return {
        "boxes": torch.tensor(np.array(gt.boxes), dtype=torch.float32).reshape(-1, 4),
        "labels": torch.tensor(np.array(gt.labels) + 1, dtype=torch.long),
        "colours": torch.tensor(np.array(gt.colours), dtype=torch.long),
        "relations": torch.tensor(np.array(gt.relations), dtype=torch.long).reshape(-1, 3),
    }


def sample_tensors(sample: Sample, vocab: Vocab | None = None
                   ) -> tuple[torch.Tensor, dict[str, torch.Tensor], GroundTruth]:
    gt = ground_truth(sample.scene, vocab or default_vocab())
    return load_image(sample.image), target(gt), gt
