"""The per-pixel organ classifier: inputs, network, probabilities, training, and its file.

Every pixel of an RGB-D frame is labelled background, leaf, stem, pedicel, or fruit by colour
(red, yellow, green). The inputs are RGB, the depth image's slope and its valid mask; the network
is five small 3x3 convolutions (dilated 1, 2, 4, 8, 1: about 31 px of context) and a 1x1 head,
27 k weights. :func:`train` samples 128 px crops of labelled frames, most of them near a fruit,
with flips and a brightness jitter, and weighs each class by the inverse square root of its pixel
count. A model file is the network's ``state_dict`` (``torch.save``); :func:`load` reads one with
``weights_only`` and checks every tensor's name and shape, so a foreign or damaged file is one
:class:`~agrilogic.errors.InputError`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from agrilogic.errors import InputError

if TYPE_CHECKING:
    import torch
    from torch import nn

CLASSES = ("background", "leaf", "stem", "pedicel", "red", "yellow", "green")
LEAF = 1  # index of "leaf" in CLASSES
FRUIT = (4, 5, 6)  # the fruit classes in CLASSES, in that order
MAX_MODEL_BYTES = 4_000_000  # a model file is about 0.12 MB; anything far larger is not one


@dataclass(frozen=True)
class Frame:
    """One labelled frame: ``rgb`` (H, W, 3) uint8, ``depth_m`` (H, W) [m], ``classes`` (H, W) indices
    into :data:`CLASSES`, ``fx_px`` the focal length [px]."""

    rgb: np.ndarray
    depth_m: np.ndarray
    classes: np.ndarray
    fx_px: float


def features(rgb: np.ndarray, depth_m: np.ndarray, fx_px: float) -> torch.Tensor:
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
    scale = fx_px / torch.where(z > 0, z, torch.ones_like(z))
    return torch.cat([x, (gx * scale * ok).clamp(-3, 3)[None], (gy * scale * ok).clamp(-3, 3)[None], valid[None]])


def network() -> nn.Sequential:
    """An untrained classifier (module docstring)."""
    from torch import nn

    layers: list[nn.Module] = []
    for c_in, c_out, d in ((6, 16, 1), (16, 16, 2), (16, 32, 4), (32, 32, 8), (32, 32, 1)):
        layers += [nn.Conv2d(c_in, c_out, 3, padding=d, dilation=d), nn.BatchNorm2d(c_out), nn.ReLU()]
    return nn.Sequential(*layers, nn.Conv2d(32, len(CLASSES), 1))


def class_probs(net: nn.Module, rgb: np.ndarray, depth_m: np.ndarray, fx_px: float) -> np.ndarray:
    """(7, H, W) per-pixel class probabilities (:data:`CLASSES` order).

    Raises:
        InputError: an RGB image and a depth image of different sizes.
    """
    import torch

    if np.shape(rgb)[:2] != np.shape(depth_m):
        raise InputError("--depth", f"the depth image is {np.shape(depth_m)[1]}x{np.shape(depth_m)[0]}, the RGB "
                                    f"image {np.shape(rgb)[1]}x{np.shape(rgb)[0]}: they must be aligned")
    with torch.no_grad():
        x = features(rgb, depth_m, fx_px)[None].contiguous(memory_format=torch.channels_last)
        return np.asarray(torch.softmax(net(x), 1)[0].numpy())


def load(path: Path, where: str = "--pixel-objects") -> nn.Sequential:
    """The classifier in ``path``, in eval mode.

    Raises:
        InputError: no such file, too large, not a torch file, or not this network's weights.
    """
    import torch

    if not path.is_file():
        raise InputError(where, f"{path}: no such pixel model file")
    if path.stat().st_size > MAX_MODEL_BYTES:
        raise InputError(where, f"{path}: {path.stat().st_size} bytes is not a pixel model "
                                f"(at most {MAX_MODEL_BYTES})")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # a torch/pickle failure of any kind means: not a model file
        raise InputError(where, f"{path}: not a pixel model file ({type(exc).__name__})") from None
    net = network()
    want = {k: tuple(v.shape) for k, v in net.state_dict().items()}
    if not isinstance(state, dict) or set(state) != set(want):
        raise InputError(where, f"{path}: not a pixel model (other weights; make one with `agrilogic sim pixel-model`)")
    for k, shape in want.items():
        v = state[k]
        if not isinstance(v, torch.Tensor) or tuple(v.shape) != shape or not bool(torch.isfinite(v.float()).all()):
            raise InputError(where, f"{path}: weight {k} is not a {shape} finite tensor")
    net.load_state_dict(state)
    return net.eval()


def train(frames: Sequence[Frame], steps: int, seed: int = 0, crop: int = 128, batch: int = 12,
          log: Callable[[str], None] | None = None) -> nn.Sequential:
    """A classifier trained on ``frames`` (module docstring); deterministic for one ``seed``."""
    import torch
    import torch.nn.functional as F

    if not frames:
        raise InputError("frames", "no labelled frames to train on")
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    xs = [features(f.rgb, f.depth_m, f.fx_px) for f in frames]
    ys = [torch.as_tensor(np.asarray(f.classes, dtype=np.int64)) for f in frames]
    counts = torch.bincount(torch.cat([y.ravel() for y in ys]), minlength=len(CLASSES)).float()
    weight = (counts.sum() / counts.clamp(min=1)) ** 0.5
    net = network().to(memory_format=torch.channels_last)
    opt = torch.optim.AdamW(net.parameters(), 3e-3, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, 3e-3, total_steps=steps)
    start = time.time()
    for step in range(steps):
        xb, yb = [], []
        for _ in range(batch):
            k = int(rng.integers(len(xs)))
            x, y = xs[k], ys[k]
            h, w = y.shape
            size = min(crop, h, w)
            fy, fx = np.nonzero(y.numpy()[::4, ::4] >= FRUIT[0])
            if len(fy) and rng.random() < 0.7:  # most crops near a fruit
                j = int(rng.integers(len(fy)))
                r0 = int(np.clip(fy[j] * 4 - size // 2 + rng.integers(-40, 40), 0, h - size))
                c0 = int(np.clip(fx[j] * 4 - size // 2 + rng.integers(-40, 40), 0, w - size))
            else:
                r0 = int(rng.integers(0, h - size)) if h > size else 0
                c0 = int(rng.integers(0, w - size)) if w > size else 0
            xc, yc = x[:, r0:r0 + size, c0:c0 + size].clone(), y[r0:r0 + size, c0:c0 + size]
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
        if log is not None and (step % 100 == 0 or step == steps - 1):
            log(f"step {step}: loss {loss.item():.4f}, {time.time() - start:.0f} s")
    return net.eval()


def save(net: nn.Module, path: Path) -> None:
    """Write ``net``'s weights to ``path`` (atomically: a failed write leaves no half file)."""
    import io

    import torch

    from agrilogic.atomic import write_atomic

    buf = io.BytesIO()
    torch.save(net.state_dict(), buf)
    write_atomic(path, buf.getvalue())
