"""Labelled frames on disk, training from them and a per-class score for the pixel classifier
(:mod:`perception.pixels.net`; issue #27, lever 2), as ``benchmarks/sgg_pixel_whatif.py`` uses them.

``agrilogic sim pixel-model`` renders and trains in one command; this keeps the frames as files
(``OUT/<seed>_<preset>.npz``: rgb, depth, cls, fx; :func:`agrilogic.sim.pixel_frames.labelled`),
so one set can train and another score.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from perception.pixels.net import CLASSES, FRUIT, Frame, class_probs
from perception.pixels.net import load as load_net
from perception.pixels.net import save as save_net
from perception.pixels.net import train as train_net

__all__ = ["CLASSES", "FRUIT", "class_probs", "load_net", "render", "score", "train"]


def render(out: Path, first: int, last: int) -> int:
    """Write every preset of the seeds ``first`` .. ``last`` - 1 as labelled frames ``OUT/<seed>_<preset>.npz``."""
    from agrilogic.sim.bundle import build_scene
    from agrilogic.sim.canopy import SCENARIOS, UnplantableDraw
    from agrilogic.sim.pixel_frames import labelled

    out.mkdir(parents=True, exist_ok=True)
    for seed in range(first, last):
        for scenario in SCENARIOS:
            path = out / f"{seed}_{scenario}.npz"
            if path.is_file():
                continue
            try:
                scene = build_scene(seed, scenario, 640, 360)
            except UnplantableDraw:
                continue
            try:
                f = labelled(scene)
                np.savez_compressed(path, rgb=f.rgb, depth=f.depth_m, cls=f.classes, fx=f.fx_px)
            finally:
                scene.close()
        print(f"seed {seed}: rendered", flush=True)
    return 0


def train(frames: Path, model_path: Path, steps: int, seed: int = 0) -> int:
    """Train the classifier (perception/pixels/net.py) on the frames ``render`` wrote."""
    shown = []
    for path in sorted(frames.glob("*.npz")):
        with np.load(path) as z:
            shown.append(Frame(z["rgb"], z["depth"], z["cls"], float(z["fx"])))
    if not shown:
        print(f"sgg_pixel_whatif: no frames (*.npz) in {frames}", file=sys.stderr)
        return 2
    start = time.time()
    net = train_net(shown, steps, seed=seed, log=lambda line: print(line, flush=True))
    save_net(net, model_path)
    print(f"{len(shown)} frames, {steps} steps in {time.time() - start:.0f} s -> {model_path}")
    return 0


def confusion(truth: np.ndarray, predicted: np.ndarray) -> np.ndarray:
    """(7, 7) pixel counts, rows the true class, columns the predicted one."""
    n = len(CLASSES)
    return np.bincount(truth.ravel().astype(np.int64) * n + predicted.ravel(), minlength=n * n).reshape(n, n)


def score(frames: Path, model_path: Path) -> int:
    net, total = load_net(model_path), np.zeros((len(CLASSES), len(CLASSES)), dtype=np.int64)
    paths = sorted(frames.glob("*.npz"))
    for path in paths:
        with np.load(path) as z:
            total += confusion(z["cls"], class_probs(net, z["rgb"], z["depth"], float(z["fx"])).argmax(axis=0))
    fruit = list(FRUIT)
    hit = total[np.ix_(fruit, fruit)].sum()
    print(f"{len(paths)} frames; recall per class: " + ", ".join(
        f"{c} {total[i, i] / max(1, total[i].sum()):.3f}" for i, c in enumerate(CLASSES)))
    print(f"fruit (any colour): recall {hit / max(1, total[fruit].sum()):.4f}, "
          f"precision {hit / max(1, total[:, fruit].sum()):.4f}")
    return 0
