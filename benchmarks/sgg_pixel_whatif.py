"""A per-pixel organ classifier on RGB-D as a helper to the detector (issue #27, lever 2; measured, not shipped).

The detector misses most fruits that are more than half hidden, and its boxes are not the visible
boxes the rule sheet ranks. This what-if trains a small fully convolutional network on the
project's own simulated frames (RGB, the depth image's slope and its valid mask) to label every
pixel background, leaf, stem, pedicel, or fruit (red, yellow, green), and then tries it two ways
on the frames of ``benchmarks/sgg_relations.py collect``:

* ``fragments``: fruit pixels that no detected fruit explains become new fruit detections. A
  detected fruit explains the pixels of the ellipse around its box (1.15 times its half sides
  plus 3 px) that lie between 0.012 m in front of its front surface and its radius plus 0.012 m
  behind it. The rest are split into parts at depth jumps over 0.025 m; a part of at least the
  ground truth's 28 px (at 640x360) that overlaps no detected fruit (IoU < 0.3) and does not touch
  one at its depth (within 4 px and 0.02 m) is added, with its colour from the pixel classes.
* ``instances`` (``grow``: the parts a detected fruit takes widen its box), ``leaves`` and
  ``objects`` (both): the hidden fruits and leaves of ``--pixel-objects``
  (:mod:`perception.pixels.objects`, which says how parts are grouped and explained).
* ``refine``: every detected fruit's box is cut to its fruit pixels at its depth (from the 20th
  percentile of their depth, 0.02 m in front to 0.04 m behind), the visible box of the rule sheet;
  ``refine-occluded`` cuts only the fruits the geometric source finds occluded.

The appended detections have no learned pair scores; ``fused`` gives their pairs the geometric
relations (perception/relations/source.py).

Both write ``OUT/<pair>/raw.npz`` beside copies of the frame's files, so the decisions come from
the real relation sources and planners: ``benchmarks/sgg_relations_decisions.py replan OUT GT_RUN``
and ``benchmarks/sgg_second_pass.py eval OUT GT_RUN`` (fruit recall by visible fraction).

Usage (``MUJOCO_GL=egl``, from the repository root):

  python benchmarks/sgg_pixel_whatif.py render OUT --seeds 5000:5017   # 8 presets per seed, 640x360
  python benchmarks/sgg_pixel_whatif.py train FRAMES MODEL.pt [--steps 600]
  python benchmarks/sgg_pixel_whatif.py score FRAMES MODEL.pt   # per-class pixel recall on other seeds' frames
  python benchmarks/sgg_pixel_whatif.py fragments DATA OUT MODEL.pt   # or instances, grow, leaves
  python benchmarks/sgg_pixel_whatif.py refine DATA OUT MODEL.pt   # or refine-occluded
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from pathlib import Path

import numpy as np
from pixel_classes import FRUIT, class_probs, load_net, render, score, train

from perception.boxes import iou_matrix
from perception.graph import default_vocab
from perception.pixels.net import LEAF
from perception.pixels.objects import box_slice, explained, hidden_fruits, hidden_leaves, parts
from perception.relations.depth import DepthView
from perception.relations.geometric import holds, relation_evidence

#: pixel colour class -> index in the model's colour vocabulary (red, green, yellow)
TO_VOCAB = {0: 0, 1: 2, 2: 1}
MIN_PX = 28  # GTConfig.min_visible_px at 640x360


def fragments(probs: np.ndarray, depth_m: np.ndarray, found: np.ndarray, fx: float, min_px: int = MIN_PX,
              jump_m: float = 0.025, new_iou: float = 0.3, touch_px: float = 4.0,
              same_m: float = 0.02) -> list[tuple[list[float], float, int]]:
    """New fruits (box, mean fruit probability, colour class 0-2) from the fruit pixels that the
    detected fruit boxes ``found`` do not explain (module docstring)."""
    z = np.asarray(depth_m, dtype=np.float64)
    p_fruit = probs[list(FRUIT)].sum(axis=0)
    fruit = (p_fruit > 0.5) & (z > 0)
    found = np.asarray(found, dtype=np.float64).reshape(-1, 4)
    free = fruit & ~explained(fruit, z, found, fx)
    depth_of = []
    for b in found:
        sl = box_slice(b, z.shape)
        v = z[sl][fruit[sl]]
        depth_of.append(float(np.median(v)) if len(v) else -1.0)
    out = []
    for box, sl, part in parts(free, z, min_px, jump_m):
        if len(found) and iou_matrix(box, found).max() >= new_iou:
            continue
        z_part = float(np.median(z[sl][part]))
        near = [box[0] <= b[2] + touch_px and b[0] <= box[2] + touch_px and box[1] <= b[3] + touch_px
                and b[1] <= box[3] + touch_px and abs(z_part - zb) < same_m
                for b, zb in zip(found, depth_of, strict=True)]
        if any(near):
            continue  # a piece of a detected fruit just outside its box
        colour = int(np.argmax([probs[c][sl][part].mean() for c in FRUIT]))
        out.append(([float(v) for v in box], float(p_fruit[sl][part].mean()), colour))
    return out


def visible_box(box: np.ndarray, fruit: np.ndarray, depth_m: np.ndarray) -> list[float] | None:
    """``box`` cut to its fruit pixels at its depth (module docstring); None with fewer than 4."""
    sl = box_slice(np.asarray(box, dtype=np.float64), depth_m.shape)
    z = depth_m[sl]
    mine = fruit[sl] & (z > 0)
    if int(mine.sum()) < 4:
        return None
    front = float(np.percentile(z[mine], 20))
    seen = mine & (z >= front - 0.02) & (z <= front + 0.04)
    rows, cols = np.nonzero(seen)
    return [float(sl[1].start + cols.min()), float(sl[0].start + rows.min()),
            float(sl[1].start + cols.max() + 1), float(sl[0].start + rows.max() + 1)]

def occluded_fruits(raw: dict[str, np.ndarray], view: DepthView, tau_det: float) -> set[int]:
    """The detections that are fruits the geometric source finds occluded by another detection."""
    classes = [default_vocab().classes[int(c)] for c in raw["labels"]]
    ev = relation_evidence(raw["boxes"], classes, view, raw["scores"] >= tau_det)
    occluded = holds(ev, ("occluded",))[:, :, 0].any(axis=1)
    return {i for i, c in enumerate(classes) if c == "fruit" and occluded[i]}


def apply(mode: str, data: Path, out: Path, model_path: Path, tau_det: float = 0.5) -> int:
    from PIL import Image

    net, added, changed = load_net(model_path), 0, 0
    for folder in sorted(p for p in data.iterdir() if (p / "raw.npz").is_file()):
        target = out / folder.name
        target.mkdir(parents=True, exist_ok=True)
        for name in ("gt.json", "depth.npy", "rgb.png"):
            shutil.copy(folder / name, target / name)
        with np.load(folder / "raw.npz") as z:
            raw: dict[str, np.ndarray] = {str(k): np.array(z[k]) for k in z.files}
        depth = np.load(folder / "depth.npy").astype(np.float64)
        camera = json.loads((folder / "gt.json").read_text(encoding="utf-8"))["camera"]
        fx = float(camera["fx"])
        probs = class_probs(net, np.asarray(Image.open(folder / "rgb.png").convert("RGB")), depth, fx)
        is_fruit = (raw["labels"] == 0) & (raw["scores"] >= tau_det)
        if mode in ("leaves", "objects"):
            new_leaves = hidden_leaves(probs, depth, raw["boxes"][(raw["labels"] == LEAF) & (raw["scores"] >= tau_det)])
            n_new = len(new_leaves)
            raw["boxes"] = np.concatenate([raw["boxes"], np.array([b for b, _ in new_leaves]).reshape(-1, 4)])
            raw["labels"] = np.concatenate([raw["labels"], np.full(n_new, LEAF, dtype=raw["labels"].dtype)])
            raw["scores"] = np.concatenate([raw["scores"], np.array([max(tau_det, q) for _, q in new_leaves])])
            raw["colours"] = np.concatenate([raw["colours"], np.zeros((n_new, raw["colours"].shape[1]))])
            added += n_new
            is_fruit = (raw["labels"] == 0) & (raw["scores"] >= tau_det)
        if mode in ("fragments", "instances", "grow", "objects"):
            if mode == "fragments":
                new = fragments(probs, depth, raw["boxes"][is_fruit], fx)
            else:
                new, grown = hidden_fruits(probs, depth, raw["boxes"][is_fruit], fx, grow=mode == "grow")
                index = np.flatnonzero(is_fruit)
                for d, box in grown.items():
                    raw["boxes"][index[d]] = box
                changed += len(grown)
            colours = np.zeros((len(new), raw["colours"].shape[1]))
            for i, (_, _, c) in enumerate(new):
                colours[i, TO_VOCAB[c]] = 1.0
            raw["boxes"] = np.concatenate([raw["boxes"], np.array([b for b, _, _ in new]).reshape(-1, 4)])
            raw["labels"] = np.concatenate([raw["labels"], np.zeros(len(new), dtype=raw["labels"].dtype)])
            raw["scores"] = np.concatenate([raw["scores"], np.array([max(tau_det, s) for _, s, _ in new])])
            raw["colours"] = np.concatenate([raw["colours"], colours])
            added += len(new)
        elif mode in ("refine", "refine-occluded"):
            fruit = probs[list(FRUIT)].sum(axis=0) > 0.5
            cut = np.flatnonzero(is_fruit)
            if mode == "refine-occluded":
                hidden = occluded_fruits(raw, DepthView.from_camera(depth, camera), tau_det)
                cut = [d for d in cut if int(d) in hidden]
            for d in cut:
                box = visible_box(raw["boxes"][d], fruit, depth)
                if box is not None:
                    raw["boxes"][d] = box
                    changed += 1
        np.savez(target / "raw.npz", **raw)  # type: ignore[arg-type]  # detections appended: the learned pairs keep their indices
    print(f"{mode}: {added} object(s) added, {changed} box(es) changed, in {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("render", help="labelled RGB-D frames of the simulated canopies")
    p.add_argument("out", type=Path)
    p.add_argument("--seeds", default="5000:5017", help="FIRST:LAST (last excluded)")
    p = sub.add_parser("train", help="train the pixel classifier on rendered frames")
    p.add_argument("frames", type=Path)
    p.add_argument("model", type=Path)
    p.add_argument("--steps", type=int, default=600)
    p = sub.add_parser("score", help="per-class pixel recall of a trained classifier")
    p.add_argument("frames", type=Path)
    p.add_argument("model", type=Path)
    for mode in ("fragments", "instances", "grow", "leaves", "objects", "refine", "refine-occluded"):
        p = sub.add_parser(mode, help=f"{mode} on a collected DATA folder")
        p.add_argument("data", type=Path)
        p.add_argument("out", type=Path)
        p.add_argument("model", type=Path)
    args = ap.parse_args(argv)
    if args.cmd == "render":
        try:
            first, last = (int(v) for v in args.seeds.split(":"))
        except ValueError:
            print(f"sgg_pixel_whatif: --seeds must be FIRST:LAST, got {args.seeds!r}", file=sys.stderr)
            return 2
        return render(args.out, first, last)
    if args.cmd == "train":
        if args.steps < 1:
            print(f"sgg_pixel_whatif: --steps must be at least 1, got {args.steps}", file=sys.stderr)
            return 2
        return train(args.frames, args.model, args.steps)
    for path in (args.frames if args.cmd == "score" else args.data, args.model):
        if not path.exists():
            print(f"sgg_pixel_whatif: {path} does not exist", file=sys.stderr)
            return 2
    if args.cmd == "score":
        return score(args.frames, args.model)
    return apply(args.cmd, args.data, args.out, args.model)


if __name__ == "__main__":
    sys.exit(main())
