"""The per-pixel organ classifier of ``benchmarks/sgg_pixel_whatif.py``: its inputs, network,
labelled frames, training and score (issue #27, lever 2; a what-if, not shipped).

Every pixel of a simulated 640x360 frame is labelled from the simulator's instance image:
background, leaf, stem, pedicel, or fruit by colour (red, yellow, green). The inputs are RGB, the
depth image's slope and its valid mask; the network is five small 3x3 convolutions and a 1x1
head (about 31 px of context). ``train`` samples 128 px crops, most of them near a fruit, with flips and a brightness
jitter, and weighs each class by the inverse square root of its pixel count.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

CLASSES = ("background", "leaf", "stem", "pedicel", "red", "yellow", "green")
FRUIT = (4, 5, 6)  # the fruit classes above, in that order

def pixel_features(rgb: np.ndarray, depth_m: np.ndarray, fx: float) -> Any:
    """(6, H, W) float tensor: RGB in [0, 1], the depth's slope along x and y (dz/dx * fx / z,
    clipped to +-3) and where the depth is valid."""
    import torch

    x = torch.as_tensor(np.array(rgb, dtype=np.float32)).permute(2, 0, 1) / 255.0
    z = torch.as_tensor(np.array(depth_m, dtype=np.float32))
    valid = (z > 0).float()
    gx, gy, ok = torch.zeros_like(z), torch.zeros_like(z), valid.clone()
    gx[:, 1:-1], gy[1:-1] = (z[:, 2:] - z[:, :-2]) / 2, (z[2:] - z[:-2]) / 2
    ok[:, 1:-1] *= valid[:, 2:] * valid[:, :-2]
    ok[1:-1] *= valid[2:] * valid[:-2]
    scale = fx / torch.where(z > 0, z, torch.ones_like(z))
    return torch.cat([x, (gx * scale * ok).clamp(-3, 3)[None], (gy * scale * ok).clamp(-3, 3)[None], valid[None]])


def pixel_net() -> Any:
    """Five 3x3 convolutions (dilated 1, 2, 4, 8, 1: about 31 px of context) and a 1x1 head."""
    from torch import nn

    layers: list[Any] = []
    for c_in, c_out, d in ((6, 16, 1), (16, 16, 2), (16, 32, 4), (32, 32, 8), (32, 32, 1)):
        layers += [nn.Conv2d(c_in, c_out, 3, padding=d, dilation=d), nn.BatchNorm2d(c_out), nn.ReLU()]
    return nn.Sequential(*layers, nn.Conv2d(32, len(CLASSES), 1))


def class_probs(net: Any, rgb: np.ndarray, depth_m: np.ndarray, fx: float) -> np.ndarray:
    """(7, H, W) per-pixel class probabilities."""
    import torch

    with torch.no_grad():
        x = pixel_features(rgb, depth_m, fx)[None].contiguous(memory_format=torch.channels_last)
        return np.asarray(torch.softmax(net(x), 1)[0].numpy())

def render(out: Path, first: int, last: int) -> int:
    from agrilogic.sim.bundle import _gt_id_image, build_scene
    from agrilogic.sim.canopy import SCENARIOS, UnplantableDraw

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
                seg = _gt_id_image(scene.obs, scene.graph)
                lut = np.zeros(int(seg.max()) + 1, dtype=np.uint8)
                for o in scene.graph["objects"]:
                    colour = next((a for a in o.get("attributes", []) if a in CLASSES[4:]), "green")
                    lut[int(o["id"])] = CLASSES.index(colour) if o["class"] == "fruit" else CLASSES.index(o["class"])
                np.savez_compressed(path, rgb=scene.obs.rgb, depth=scene.obs.depth_m.astype(np.float32),
                                    cls=lut[seg], fx=float(scene.obs.intrinsics.fx))
            finally:
                scene.close()
        print(f"seed {seed}: rendered", flush=True)
    return 0


def train(frames: Path, model_path: Path, steps: int, seed: int = 0, crop: int = 128, batch: int = 12) -> int:
    import torch
    import torch.nn.functional as F

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    xs, ys = [], []
    for path in sorted(frames.glob("*.npz")):
        with np.load(path) as z:
            xs.append(pixel_features(z["rgb"], z["depth"], float(z["fx"])))
            ys.append(torch.as_tensor(z["cls"].astype(np.int64)))
    if not xs:
        print(f"sgg_pixel_whatif: no frames (*.npz) in {frames}", file=sys.stderr)
        return 2
    counts = torch.bincount(torch.cat([y.ravel() for y in ys]), minlength=len(CLASSES)).float()
    weight = (counts.sum() / counts.clamp(min=1)) ** 0.5
    net = pixel_net().to(memory_format=torch.channels_last)
    opt = torch.optim.AdamW(net.parameters(), 3e-3, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, 3e-3, total_steps=steps)
    start = time.time()
    for step in range(steps):
        xb, yb = [], []
        for _ in range(batch):
            k = int(rng.integers(len(xs)))
            x, y = xs[k], ys[k]
            h, w = y.shape
            fy, fx = np.nonzero(y.numpy()[::4, ::4] >= FRUIT[0])
            if len(fy) and rng.random() < 0.7:  # most crops near a fruit
                j = int(rng.integers(len(fy)))
                r0 = int(np.clip(fy[j] * 4 - crop // 2 + rng.integers(-40, 40), 0, h - crop))
                c0 = int(np.clip(fx[j] * 4 - crop // 2 + rng.integers(-40, 40), 0, w - crop))
            else:
                r0, c0 = int(rng.integers(0, h - crop)), int(rng.integers(0, w - crop))
            xc, yc = x[:, r0:r0 + crop, c0:c0 + crop].clone(), y[r0:r0 + crop, c0:c0 + crop]
            if rng.random() < 0.5:
                xc, yc = xc.flip(-1), yc.flip(-1)
                xc[3] = -xc[3]
            xc[:3] = (xc[:3] * float(rng.uniform(0.8, 1.2))).clamp(0, 1)
            xb.append(xc)
            yb.append(yc)
        loss = F.cross_entropy(net(torch.stack(xb).contiguous(memory_format=torch.channels_last)),
                               torch.stack(yb), weight=weight / weight.mean())
        opt.zero_grad()
        loss.backward()  # type: ignore[no-untyped-call]
        opt.step()
        sched.step()
        if step % 100 == 0 or step == steps - 1:
            print(f"step {step}: loss {loss.item():.4f}, {time.time() - start:.0f} s", flush=True)
    model_path.parent.mkdir(parents=True, exist_ok=True)
    torch.save(net.state_dict(), model_path)
    print(f"{len(xs)} frames, {steps} steps in {time.time() - start:.0f} s -> {model_path}")
    return 0

def load_net(model_path: Path) -> Any:
    import torch

    torch.set_num_threads(1)
    net = pixel_net()
    net.load_state_dict(torch.load(model_path, weights_only=True))
    return net.eval()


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
