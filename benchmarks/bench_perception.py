"""Benchmark the scene-graph generator on CPU; prints a Markdown table.

1. Inference per image at 640x360 (goal <= 1 s), per backbone at its default network size
   (ResNet-50-FPN 600/1000 as in Table 1; MobileNetV3-FPN 320/640) with the Motifs head of a
   training profile (``--profile cpu``: rect branch 32 wide, at most 256 pair candidates;
   ``paper``: SGG-Benchmark's widths and every ordered pair): the detector alone, and the full
   SGDet cascade (detector + Motifs context + pairs + colour head) with the most objects the
   model keeps (``max_objects``, 40). The weights are untrained, which is the worst case for
   the relation stage: the detector returns its full quota of boxes.
2. Training throughput: images per second of full training steps (detector losses + Motifs
   losses, batch 1) on drawn 640x360 canopies.

Numbers depend on the CPU and on what else runs on it; the table says how many threads.

Usage: python benchmarks/bench_perception.py [--backbones mobilenet_v3,resnet50] [--runs 3]
       [--train-steps 3] [--threads 2]
"""

from __future__ import annotations

import argparse
import statistics
import time


def _time(fn, runs: int) -> float:  # type: ignore[no-untyped-def]
    fn()  # warm-up (allocations, first-call dispatch)
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def _bench(backbone: str, images: list, targets: list, args: argparse.Namespace) -> tuple[str, ...]:  # type: ignore[type-arg]
    """One table row: sizes, inference times, training throughput of one backbone."""
    from dataclasses import replace

    import torch

    from perception.model.detector import DetectorConfig
    from perception.model.runs import profile_config
    from perception.model.sgg import SceneGraphModel

    torch.manual_seed(0)
    cfg = profile_config(args.profile, "bench", "").model
    model = SceneGraphModel(replace(cfg, detector=DetectorConfig(backbone=backbone)))
    lo, hi = model.config.detector.sizes
    model.eval()

    def detect() -> None:
        with torch.no_grad():
            model.detector([images[0]])

    def sgdet() -> None:
        model.predict([images[0]], "sgdet")

    t_det = _time(detect, args.runs)
    t_sgg = _time(sgdet, args.runs)
    n_obj = len(model.predict([images[0]], "sgdet")[0]["labels"])
    model.train()
    opt = torch.optim.SGD(model.parameters(), lr=1e-3, momentum=0.9)

    def step(k: int) -> None:
        parts = model.losses([images[k % len(images)]], [targets[k % len(targets)]])
        loss = torch.stack(list(parts.values())).sum()
        opt.zero_grad()
        loss.backward()  # type: ignore[no-untyped-call]
        opt.step()

    step(0)
    t0 = time.perf_counter()
    for k in range(args.train_steps):
        step(k + 1)
    per_step = (time.perf_counter() - t0) / max(args.train_steps, 1)
    params = sum(p.numel() for p in model.parameters()) / 1e6
    return (backbone, f"{lo}/{hi}", f"{params:.1f}", f"{t_det:.2f}", f"{t_sgg:.2f}", str(n_obj),
            f"{1.0 / per_step:.2f}", f"{per_step:.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--backbones", default="mobilenet_v3,resnet50")
    ap.add_argument("--runs", type=int, default=3, help="timed inference runs (median)")
    ap.add_argument("--train-steps", type=int, default=3, help="timed training steps (after one warm-up)")
    ap.add_argument("--threads", type=int, default=None, help="torch threads (default: torch's choice)")
    ap.add_argument("--profile", default="cpu", choices=("cpu", "paper"),
                    help="the Motifs head of this training profile (cpu: rect 32, 256 pair candidates)")
    ap.add_argument("--width", type=int, default=640)
    ap.add_argument("--height", type=int, default=360)
    args = ap.parse_args()

    import numpy as np
    import torch

    from perception.data.synthetic import CanopySpec, draw_canopy
    from perception.graph import ground_truth
    from perception.model.tensors import target

    if args.threads:
        torch.set_num_threads(args.threads)
    spec = CanopySpec(width=args.width, height=args.height, stems=(2, 3), fruits_per_stem=(2, 4))
    drawn = [draw_canopy(seed, spec) for seed in range(4)]
    images = [torch.from_numpy(np.asarray(img, dtype=np.float32) / 255.0).permute(2, 0, 1) for img, _ in drawn]
    targets = [target(ground_truth(scene)) for _, scene in drawn]
    rows = [_bench(b.strip(), images, targets, args) for b in args.backbones.split(",") if b.strip()]
    print(f"Perception on CPU ({torch.get_num_threads()} torch threads), {args.width}x{args.height} input, "
          f"'{args.profile}' head, median of {args.runs} runs, {args.train_steps} training steps, "
          "untrained weights\n")
    print("| backbone | network size | params [M] | detector [s/img] | SGDet cascade [s/img] | objects | "
          "train [img/s] | train [s/step] |")
    print("|---|---|---|---|---|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
