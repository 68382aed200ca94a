"""Re-detect the collected frames with another model or another network input size (issue #27, lever 2).

``benchmarks/sgg_relations.py collect`` keeps each campaign frame with the shipped model's raw
SGDet output. This script runs a different model folder (``--checkpoint``: a training run, a
shipped name) and/or the same model at another input size (``--min-size`` / ``--max-size``: the
detector's resize of the shorter / longer side, 360 / 640 as trained) on those frames, and writes
``OUT/<pair>/raw.npz`` (every detection and every pair, as ``collect`` does) beside copies of the
frame's files, with the CPU seconds of each frame in ``sgdet_cpu_s.txt`` (``collect``'s ``sgdet_s.txt``
holds wall seconds). Existing frames are skipped
(resumable). The outputs then go through the same evaluations as the first pass:

  python benchmarks/sgg_second_pass.py eval OUT GT_RUN          # fruit recall by visible fraction
  python benchmarks/sgg_relations_decisions.py replan OUT GT_RUN  # decisions per relation source

Usage (``MUJOCO_GL=egl``, from the repository root):

  python benchmarks/sgg_redetect.py DATA OUT [--checkpoint SPEC] [--min-size 450 --max-size 800]
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

FRAME_FILES = ("gt.json", "depth.npy", "rgb.png")


def set_input_size(model: Any, min_size: int | None, max_size: int | None) -> tuple[int, int]:
    """Set the detector's resize (shorter side, longer side cap) where given; returns the sizes in use.

    Raises:
        ValueError: a size that is not a positive number of pixels, or a shorter side above the longer.
    """
    transform = model.detector.transform
    lo = int(transform.min_size[0]) if min_size is None else min_size
    hi = int(transform.max_size) if max_size is None else max_size
    if lo <= 0 or hi <= 0 or lo > hi:
        raise ValueError(f"input size {lo}/{hi}: expected 0 < min-size <= max-size")
    transform.min_size, transform.max_size = (lo,), hi
    return lo, hi


def frames(data: Path) -> list[Path]:
    """The collected frames of ``data`` (folders with a raw first-pass output and the frame's files)."""
    return sorted(p for p in data.iterdir()
                  if (p / "raw.npz").is_file() and all((p / f).is_file() for f in FRAME_FILES))


def run(data: Path, out: Path, checkpoint: str | None, min_size: int | None, max_size: int | None) -> int:
    todo = frames(data) if data.is_dir() else []
    if not todo:
        print(f"sgg_redetect: error: {data}: no collected frames (run benchmarks/sgg_relations.py collect)",
              file=sys.stderr)
        return 2
    import torch

    from perception.model.predict import Predictor, load_model
    from perception.model.tensors import load_image
    from perception.shipped import resolve_model

    torch.set_num_threads(1)
    model, _ = load_model(resolve_model(checkpoint))
    lo, hi = set_input_size(model, min_size, max_size)
    predictor = Predictor(model)  # the raw SGDet output as collect takes it: every detection and pair
    cpu = []
    for folder in todo:
        target = out / folder.name
        if (target / "raw.npz").is_file():
            continue
        target.mkdir(parents=True, exist_ok=True)
        for name in FRAME_FILES:
            shutil.copy(folder / name, target / name)
        image = load_image(folder / "rgb.png")
        start = time.process_time()
        raw = predictor.raw(image, "sgdet")
        cpu.append(time.process_time() - start)
        np.savez(target / "raw.npz", **raw)
        (target / "sgdet_cpu_s.txt").write_text(f"{cpu[-1]:.4f}\n", encoding="utf-8")
        print(f"{folder.name}: {len(raw['labels'])} detections, {cpu[-1]:.2f} s CPU", flush=True)
    if cpu:
        print(f"input {lo}/{hi}: {np.median(cpu):.2f} s CPU per frame (median), {max(cpu):.2f} s at most")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path, help="frames of benchmarks/sgg_relations.py collect")
    ap.add_argument("out", type=Path, help="folder for the new raw outputs (resumed)")
    ap.add_argument("--checkpoint", default=None, help="model folder or name (default: the shipped model)")
    ap.add_argument("--min-size", type=int, default=None, help="network input shorter side [px]")
    ap.add_argument("--max-size", type=int, default=None, help="network input longer side [px]")
    args = ap.parse_args(argv)
    from agrilogic.errors import InputError

    try:
        return run(args.data, args.out, args.checkpoint, args.min_size, args.max_size)
    except (InputError, ValueError, OSError) as exc:
        print(f"sgg_redetect: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
