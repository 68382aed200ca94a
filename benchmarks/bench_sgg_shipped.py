"""SGDet speed of a trained scene-graph model (default: the shipped ``sim-motifs``) on simulated images.

Renders ``--scenes`` simulated canopies (seeds 700000+, outside the training seeds) at 640x360 and
320x180, then times ``Predictor.scene`` (image file -> admitted core scene: SGDet + gates) per image
after one warm-up, with ``--threads`` torch threads. Prints a Markdown table (median, min, max [s]).
Goal (issue): <= 1 s median per 640x360 image on 2 cores.

Usage: MUJOCO_GL=egl python benchmarks/bench_sgg_shipped.py [--checkpoint sim-motifs] [--scenes 10] [--threads 2]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", default=None)
    ap.add_argument("--scenes", type=int, default=10)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    import torch  # before MuJoCo's EGL context (importing torchvision after it segfaults)

    from agrilogic.gates import AdmissionConfig
    from perception.model.predict import Predictor, load_model
    from perception.shipped import resolve_model

    torch.set_num_threads(args.threads)
    path = resolve_model(args.checkpoint)
    model, _ = load_model(path)
    predictor = Predictor(model, AdmissionConfig(), name=path.name)
    os.environ.setdefault("MUJOCO_GL", "egl")
    from machine import cpu_name

    from agrilogic.sim.bundle import generate_scene, write_bundle
    from agrilogic.sim.canopy import SCENARIOS

    names = sorted(SCENARIOS)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for w, h in ((640, 360), (320, 180)):
            images = []
            for k in range(args.scenes):
                scene = generate_scene(700000 + k, names[k % len(names)], w, h)
                try:
                    images.append(write_bundle(scene, Path(tmp) / f"{w}_{k}") / "rgb.png")
                finally:
                    scene.close()
            predictor.scene(images[0])  # warm-up
            times = []
            for image in images:
                t0 = time.perf_counter()
                predictor.scene(image)
                times.append(time.perf_counter() - t0)
            rows.append((f"{w}x{h}", len(times), statistics.median(times), min(times), max(times)))
    print(f"SGDet + gates, model {path.name}, {args.threads} torch threads, {cpu_name()}, "
          f"load average {os.getloadavg()[0]:.1f}\n")
    print("| image | images | median s | min s | max s |\n|---|---:|---:|---:|---:|")
    for name, n, med, lo, hi in rows:
        print(f"| {name} | {n} | {med:.3f} | {lo:.3f} | {hi:.3f} |")


if __name__ == "__main__":
    main()
