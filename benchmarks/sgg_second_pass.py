"""A second detection pass on tiles around the first pass's fruits (issue #27, lever 2; measured, not shipped).

The detector resizes every input to a shorter side of 360 px, so a 320x180 tile of a 640x360
frame is seen at twice the scale. ``run`` takes each frame that ``benchmarks/sgg_relations.py
collect`` kept, covers the hull of its fruit detections (s >= tau_det) with such tiles (20 %
overlap), runs the shipped model on each, and adds every fruit the tile finds (s >= tau_det,
not cut by the tile's edge) that overlaps no fruit already found (IoU < ``--new-iou``). It
writes the merged detections as ``OUT/<pair>/raw.npz`` beside copies of the frame's files, with
no relation scores (the geometric source derives them). ``eval`` prints fruit recall by visible
fraction and the decision agreement of the geometric relations on a DATA folder (the first
pass's own folder for the comparison), with K_rel = 100 and with every relation kept.

Usage (``MUJOCO_GL=egl``, from the repository root):

  python benchmarks/sgg_second_pass.py run DATA OUT [--tile 320x180] [--new-iou 0.3]
  python benchmarks/sgg_second_pass.py eval DATA GT_RUN
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

BANDS = (("0-0.25", 0.0, 0.25), ("0.25-0.5", 0.25, 0.5), ("0.5-1", 0.5, 1.01))


def tiles(fruit_boxes: np.ndarray, width: int, height: int, tile_w: int, tile_h: int,
          overlap: float = 0.2) -> list[tuple[int, int]]:
    """Top-left corners of the tiles that cover the hull of ``fruit_boxes`` (none without fruit)."""
    if len(fruit_boxes) == 0:
        return []
    hull = fruit_boxes[:, 0].min(), fruit_boxes[:, 1].min(), fruit_boxes[:, 2].max(), fruit_boxes[:, 3].max()

    def centres(lo: float, hi: float, size: int) -> list[float]:
        n = max(1, int(np.ceil((hi - lo) / (size * (1.0 - overlap)))))
        return [(lo + hi) / 2.0] if n == 1 else list(np.linspace(lo + size / 2.0, hi - size / 2.0, n))

    out = []
    for cx in centres(hull[0], hull[2], tile_w):
        for cy in centres(hull[1], hull[3], tile_h):
            corner = (int(np.clip(cx - tile_w / 2.0, 0, max(0, width - tile_w))),
                      int(np.clip(cy - tile_h / 2.0, 0, max(0, height - tile_h))))
            if corner not in out:
                out.append(corner)
    return out


def whole_in_tile(boxes: np.ndarray, x0: int, y0: int, tile_w: int, tile_h: int, width: int, height: int,
                  margin_px: float = 2.0) -> np.ndarray:
    """Boxes (image pixels) not cut by a tile edge that lies inside the image."""
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    left = (b[:, 0] > x0 + margin_px) | (x0 == 0)
    top = (b[:, 1] > y0 + margin_px) | (y0 == 0)
    right = (b[:, 2] < x0 + tile_w - margin_px) | (x0 + tile_w >= width)
    bottom = (b[:, 3] < y0 + tile_h - margin_px) | (y0 + tile_h >= height)
    return np.asarray(left & top & right & bottom)


def new_fruits(found: np.ndarray, candidates: np.ndarray, new_iou: float) -> np.ndarray:
    """Which candidate boxes overlap no box already found by IoU >= ``new_iou``."""
    from perception.boxes import iou_matrix

    if len(candidates) == 0 or len(found) == 0:
        return np.ones(len(candidates), dtype=bool)
    return np.asarray(iou_matrix(candidates, found).max(axis=1) < new_iou)


def run(data: Path, out: Path, tile_w: int, tile_h: int, new_iou: float, tau_det: float) -> int:
    import torch

    from perception.model.predict import load_model
    from perception.model.tensors import load_image
    from perception.shipped import resolve_model

    torch.set_num_threads(1)
    model, _ = load_model(resolve_model(None))
    cpu = []
    for folder in sorted(p for p in data.iterdir() if (p / "raw.npz").is_file()):
        target = out / folder.name
        if (target / "raw.npz").is_file():
            continue
        target.mkdir(parents=True, exist_ok=True)
        for name in ("gt.json", "depth.npy", "rgb.png"):
            shutil.copy(folder / name, target / name)
        with np.load(folder / "raw.npz") as z:
            raw = {k: z[k] for k in z.files}
        image = load_image(folder / "rgb.png")
        height, width = int(image.shape[-2]), int(image.shape[-1])
        fruit = (raw["labels"] == 0) & (raw["scores"] >= tau_det)
        boxes, scores, colours = [raw["boxes"]], [raw["scores"]], [raw["colours"]]
        labels = [raw["labels"]]
        found = raw["boxes"][fruit]
        start = time.process_time()
        for x0, y0 in tiles(found, width, height, tile_w, tile_h):
            with torch.no_grad():
                r = model.predict([image[:, y0:y0 + tile_h, x0:x0 + tile_w]], "sgdet", None,
                                  pair_score_floor=tau_det)[0]
            k = (r["labels"] == 0) & (r["scores"] >= tau_det)
            b = r["boxes"][k] + np.array([x0, y0, x0, y0], dtype=np.float64)
            keep = whole_in_tile(b, x0, y0, tile_w, tile_h, width, height)
            keep[keep] = new_fruits(found, b[keep], new_iou)
            boxes.append(b[keep])
            scores.append(r["scores"][k][keep])
            colours.append(r["colours"][k][keep])
            labels.append(np.zeros(int(keep.sum()), dtype=np.int64))
            found = np.vstack([found, b[keep]])
        cpu.append(time.process_time() - start)
        np.savez(target / "raw.npz", boxes=np.concatenate(boxes), labels=np.concatenate(labels),
                 scores=np.concatenate(scores), colours=np.concatenate(colours),
                 pairs=np.zeros((0, 2), dtype=np.int64), rel_scores=np.zeros((0, 4)))
        print(f"{folder.name}: {sum(len(x) for x in labels[1:])} fruit(s) added, {cpu[-1]:.2f} s CPU", flush=True)
    if cpu:
        print(f"second pass: {np.median(cpu):.2f} s CPU per frame (median), {max(cpu):.2f} s at most")
    return 0


def evaluate(data: Path, gt_run: Path, tau_det: float) -> int:
    from perception.boxes import iou_matrix

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import sgg_ceiling
    from sgg_relations_decisions import ALL_RELATIONS, agreement, replan

    from perception.graph import default_vocab

    found = {name: [0, 0] for name, _, _ in BANDS}
    unmatched = detections = 0
    for folder in sorted(p for p in data.iterdir() if (p / "raw.npz").is_file()):
        with np.load(folder / "raw.npz") as z:
            boxes = z["boxes"][(z["labels"] == 0) & (z["scores"] >= tau_det)]
        truth = [o for o in json.loads((folder / "gt.json").read_text(encoding="utf-8"))["objects"]
                 if o["class"] == "fruit"]
        gt_boxes = np.array([o["bbox"] for o in truth], dtype=np.float64).reshape(-1, 4)
        iou = iou_matrix(gt_boxes, boxes) if len(boxes) and len(gt_boxes) else np.zeros((len(gt_boxes), 0))
        for g, o in enumerate(truth):
            name = next(n for n, lo, hi in BANDS if lo <= float(o["visible_fraction"]) < hi)
            found[name][0] += 1
            found[name][1] += bool(iou.shape[1] and iou[g].max() >= 0.5)
        detections += len(boxes)
        unmatched += int((iou.max(axis=0) < 0.5).sum()) if iou.size else len(boxes)
    print("fruit recall by visible fraction: " + ", ".join(f"{n} {h}/{t}" for n, (t, h) in found.items())
          + f"; {detections} fruit detections, {unmatched} matching no fruit")

    def transform(pred: Any, gt: Any, view: Any) -> Any:
        return sgg_ceiling.with_truth_parts(pred, gt, frozenset(), tau_det, n_colours)

    n_colours = len(default_vocab().colours)
    for k_rel, shown in ((100, "100"), (ALL_RELATIONS, "all")):
        rows = replan(data, gt_run, ["geometric"], tau_det, k_rel, None, transform, quiet=True)
        for label in sorted({k[2] for k in rows}):
            ok, n, _ = agreement([r for k, r in rows.items() if k[2] == label])
            print(f"K_rel {shown}, {label}: decision {ok}/{n}")
    return 0


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("run")
    p.add_argument("data", type=Path)
    p.add_argument("out", type=Path)
    p.add_argument("--tile", default="320x180", help="tile size WxH in pixels")
    p.add_argument("--new-iou", type=float, default=0.3)
    p.add_argument("--tau-det", type=float, default=0.5)
    p = sub.add_parser("eval")
    p.add_argument("data", type=Path)
    p.add_argument("gt_run", type=Path)
    p.add_argument("--tau-det", type=float, default=0.5)
    args = ap.parse_args(argv)
    if args.cmd == "run":
        w, h = (int(v) for v in args.tile.lower().split("x"))
        return run(args.data, args.out, w, h, args.new_iou, args.tau_det)
    return evaluate(args.data, args.gt_run, args.tau_det)


if __name__ == "__main__":
    sys.exit(main())
