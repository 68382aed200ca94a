"""Training: deterministic seeds, resumable checkpoints, a progress bar, a config beside each checkpoint.

A run lives in one folder (default ``~/.cache/agrilogic/models/NAME/``, or under
``$AGRILOGIC_CACHE/models/``): ``checkpoint.pt`` (model, optimizer, scheduler, step, RNG
states), ``config.json`` (the training and model configuration and the data it saw) and
``log.jsonl`` (one line of losses per step). Re-running with ``resume=True`` continues from
the last checkpoint. The schedule is Table 1's, scaled to ``steps``: SGD with momentum 0.9,
weight decay 1e-4, the learning rate divided by 10 at 50 % and 75 % of the steps (20k and
30k of 40k), after a short linear warm-up.
"""

from __future__ import annotations

import io
import json
import random
import sys
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.jsonio import JsonObject
from perception.data.coco import drop_summary
from perception.data.scenes import load_samples
from perception.digest import DIGEST, MAX_CHECKPOINT_BYTES, read_bounded, read_digest, read_verified, write_digest
from perception.graph import default_vocab
from perception.model.cache import build_cache, collate
from perception.model.detector import DetectorConfig
from perception.model.freq_bias import frequency_bias
from perception.model.motifs import MotifsConfig
from perception.model.sgg import ModelConfig, SceneGraphModel, relation_weights
from perception.model.tensors import sample_tensors
from perception.model.weights import first_line, load_state_into, load_tensor_file, load_weights, pick_device
from perception.shipped import cache_dir, check_run_name

CHECKPOINT, CONFIG, LOG = "checkpoint.pt", "config.json", "log.jsonl"


def default_dir(name: str) -> Path:
    """``$AGRILOGIC_CACHE/models/NAME`` (default cache ``~/.cache/agrilogic``).

    Raises:
        InputError: ``name`` is not one folder name (``../..`` would leave the model cache).
    """
    return cache_dir(check_run_name(name))


@dataclass(frozen=True)
class TrainConfig:
    """One training run (learning rate per image batch; Table 1 uses 0.015 at batch 16)."""

    name: str
    data: str
    data_format: str = "auto"
    images_dir: str | None = None
    relationships_dir: str | None = None
    split_seed: int = 0
    train_split: str | None = "train"  # None: every sample (no held-out split)
    steps: int = 40000
    batch_size: int = 2
    lr: float = 0.015 * 2 / 16
    momentum: float = 0.9
    weight_decay: float = 1e-4
    lr_steps: tuple[float, float] = (0.5, 0.75)
    warmup: int = 100
    seed: int = 0
    checkpoint_every: int = 500
    train_detector: bool = True
    relations: bool | None = None  # None: on when the training split has relations
    model: ModelConfig = field(default_factory=ModelConfig)
    out_dir: str | None = None
    device: str = "auto"  # auto: CUDA when available, else CPU
    cache_features: bool = True  # efficientnet_lite0: cache the frozen trunk per image and its mirror
    freeze_detector: bool = False  # train only Motifs, the relation and colour heads (a second stage)
    relation_balance: float = 0.0  # alpha of the predicate loss weights (perception.model.sgg.relation_weights)
    pair_label: str = "random"  # a pair with several predicates: "random" one, or its "rarest" in the split
    relation_stage: int = 0  # steps of a second stage on the frozen detector (perception.model.stages); 0: none

    @property
    def directory(self) -> Path:
        return Path(self.out_dir).expanduser() if self.out_dir else default_dir(self.name)

    def to_json(self) -> JsonObject:
        raw = asdict(self)
        raw["model"] = self.model.to_json()
        raw["lr_steps"] = list(self.lr_steps)
        return raw

    @staticmethod
    def from_json(raw: dict[str, Any]) -> TrainConfig:
        rest = {k: v for k, v in raw.items() if k != "model"}
        rest["lr_steps"] = tuple(rest.get("lr_steps", (0.5, 0.75)))
        return TrainConfig(model=ModelConfig.from_json(raw.get("model", {})), **rest)


def seed_everything(seed: int) -> torch.Generator:
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch.manual_seed(seed)
    return torch.Generator().manual_seed(seed)


def _checkpoint_bytes(state: Mapping[str, object]) -> bytes:
    """``torch.save`` into memory, so the checkpoint goes to disk through the one atomic write."""
    buf = io.BytesIO()
    torch.save(state, buf)
    return buf.getvalue()


@dataclass(frozen=True)
class TrainResult:
    directory: Path
    step: int
    losses: list[float]


def _lr_factor(cfg: TrainConfig, step: int) -> float:
    warm = min(1.0, (step + 1) / cfg.warmup) if cfg.warmup else 1.0
    drops = sum(step >= int(f * cfg.steps) for f in cfg.lr_steps)
    return warm * (0.1**drops)


def train(cfg: TrainConfig, resume: bool = True, progress: bool = True, weights: str | None = None) -> TrainResult:
    """Train (or continue) one run; returns where it lives, the last step and the step losses.

    Raises:
        InputError: no training samples, or unusable data / weights.
    """
    from tqdm import tqdm

    out = cfg.directory
    out.mkdir(parents=True, exist_ok=True)
    generator = seed_everything(cfg.seed)
    dropped: dict[str, int] = {}
    samples = load_samples(cfg.data, cfg.data_format, cfg.train_split, cfg.images_dir, cfg.relationships_dir,
                           cfg.split_seed, dropped)
    note = drop_summary(dropped)
    if note and progress:  # never silently: how many annotations are not objects, and why
        print(f"agrilogic: note: {note}", file=sys.stderr)
    if not samples:
        raise InputError(cfg.data, "no training samples in this split")
    vocab = default_vocab()
    data = [sample_tensors(s, vocab) for s in samples]
    gts = [g for _, _, g in data]
    has_rel = any(len(g.relations) for g in gts)
    model_cfg = replace(cfg.model, relations=has_rel if cfg.relations is None else cfg.relations)
    bias = frequency_bias(gts, len(vocab.classes), len(vocab.predicates))
    model = SceneGraphModel(model_cfg, bias)
    if cfg.freeze_detector:  # the detector (trunk, FPN, RPN, box head) as trained in the first stage
        for p in model.detector.parameters():
            p.requires_grad_(False)
    device = pick_device(cfg.device)
    params = [p for p in model.parameters() if p.requires_grad]
    opt = torch.optim.SGD(params, lr=cfg.lr, momentum=cfg.momentum, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda s: _lr_factor(cfg, s))
    start = 0
    ckpt = out / CHECKPOINT
    if resume and ckpt.exists():
        start = _resume(ckpt, model, opt, sched, generator, device)
    elif weights:
        load_weights(model, weights)
    rel = np.concatenate([np.asarray(g.relations).reshape(-1, 3)[:, 2] for g in gts] or [np.zeros(0)])
    counts = np.bincount(rel.astype(np.int64), minlength=len(vocab.predicates))
    if cfg.relation_balance:
        model.relation_loss_weights.copy_(relation_weights(counts, cfg.relation_balance))
    if cfg.pair_label == "rarest":
        model.pair_label_counts.copy_(torch.as_tensor(counts, dtype=torch.float32))
    elif cfg.pair_label != "random":
        raise InputError("pair_label", f"expected random or rarest, got {cfg.pair_label!r}")
    meta = {"train": cfg.to_json() | {"model": model_cfg.to_json()}, "num_train_images": len(data),
            "vocab": {"classes": vocab.classes, "predicates": vocab.predicates, "colours": vocab.colours}}
    (out / DIGEST).unlink(missing_ok=True)  # the folder changes: its digest is written with each checkpoint
    write_atomic(out / CONFIG, json.dumps(meta, indent=1) + "\n")
    model.to(device)
    model.train()
    cache = None
    if cfg.cache_features and hasattr(model.detector.backbone, "from_cached"):
        cache = build_cache(model, [(im.to(device), t) for im, t, _ in data], progress=progress)
    pool = len(cache) if cache is not None else len(data)
    losses: list[float] = []
    order: list[int] = []
    bar = tqdm(range(start, cfg.steps), initial=start, total=cfg.steps, disable=not progress,
               desc=cfg.name, unit="step", dynamic_ncols=True)
    with (out / LOG).open("a", encoding="utf-8") as log:
        for step in bar:
            if len(order) < cfg.batch_size:
                order += torch.randperm(pool, generator=generator).tolist()
            batch, order = order[: cfg.batch_size], order[cfg.batch_size:]
            if cache is not None:
                cached, images_t, targets_t, targets = collate([cache[i] for i in batch], device)
                parts = model.losses_cached(cached, images_t, targets_t, targets, generator,
                                            train_detector=cfg.train_detector and not cfg.freeze_detector)
            else:
                images = [data[i][0].to(device) for i in batch]
                targets = [{k: v.to(device) for k, v in data[i][1].items()} for i in batch]
                parts = model.losses(images, targets, generator,
                                     train_detector=cfg.train_detector and not cfg.freeze_detector)
            loss = torch.stack(list(parts.values())).sum()
            if not torch.isfinite(loss):
                raise InputError(cfg.name, f"the loss diverged at step {step} ({float(loss.detach())}); lower --lr")
            opt.zero_grad(set_to_none=True)
            loss.backward()  # type: ignore[no-untyped-call]
            torch.nn.utils.clip_grad_norm_(params, 5.0)
            opt.step()
            sched.step()
            value = float(loss.detach())
            losses.append(value)
            bar.set_postfix(loss=f"{value:.3f}", lr=f"{sched.get_last_lr()[0]:.2g}")
            log.write(json.dumps({"step": step + 1, "loss": value,
                                  **{k: round(float(v.detach()), 5) for k, v in parts.items()}}) + "\n")
            if (step + 1) % cfg.checkpoint_every == 0 or step + 1 == cfg.steps:
                write_atomic(ckpt, _checkpoint_bytes({
                    "model": model.state_dict(), "optimizer": opt.state_dict(), "scheduler": sched.state_dict(),
                    "step": step + 1, "generator": generator.get_state(), "torch_rng": torch.get_rng_state(),
                    "config": meta}))
                write_digest(out)
    bar.close()
    if ckpt.is_file():
        write_digest(out)  # also when nothing was left to train (a finished run resumed)
    return TrainResult(out, max(start, cfg.steps) if losses else start, losses)


def read_checkpoint(ckpt: Path) -> dict[str, Any]:
    """A training run's ``checkpoint.pt``, as data only, checked against the run's digest when it has one.

    Raises:
        InputError: unreadable, damaged (differs from ``digest.json``), or not a training checkpoint.
    """
    folder = ckpt.parent
    data = read_verified(ckpt, read_digest(folder), MAX_CHECKPOINT_BYTES, "checkpoint") \
        if (folder / DIGEST).is_file() else read_bounded(ckpt, MAX_CHECKPOINT_BYTES, "checkpoint")
    state = load_tensor_file(data, str(ckpt))
    keys = ("model", "optimizer", "scheduler", "step", "generator", "torch_rng")
    if not isinstance(state, dict) or any(k not in state for k in keys) or isinstance(state["step"], bool) \
            or not isinstance(state["step"], int):
        raise InputError(str(ckpt), f"not a training checkpoint (needs {', '.join(keys)}); start over with --no-resume")
    return state


def _resume(ckpt: Path, model: SceneGraphModel, opt: torch.optim.Optimizer, sched: torch.optim.lr_scheduler.LRScheduler,
            generator: torch.Generator, device: torch.device) -> int:
    """Put a run's last checkpoint back in place; returns its step."""
    state = read_checkpoint(ckpt)
    load_state_into(model, state["model"], str(ckpt))
    model.to(device)
    try:
        opt.load_state_dict(state["optimizer"])
        sched.load_state_dict(state["scheduler"])
        generator.set_state(state["generator"])
        torch.set_rng_state(state["torch_rng"])
    except (RuntimeError, ValueError, TypeError, KeyError) as exc:
        raise InputError(str(ckpt), f"the training state does not resume ({first_line(exc)}); "
                                    "start over with --no-resume") from None
    return int(state["step"])


def small_config(name: str, data: str, steps: int, backbone: str = "mobilenet_v3", **kw: Any) -> TrainConfig:
    """A tiny configuration (narrow Motifs, small input) for smoke runs and tests."""
    size = kw.pop("min_size", None), kw.pop("max_size", None)
    det = DetectorConfig(backbone=backbone, min_size=size[0], max_size=size[1], representation=256,
                         box_batch=64, rpn_batch=64, detections_per_img=16)
    mot = MotifsConfig(hidden=64, embed=32, pos=16, pair=128)
    model = ModelConfig(detector=det, motifs=mot, max_pairs=64, max_fg_pairs=32, max_objects=16)
    return TrainConfig(name=name, data=data, steps=steps, model=model, **kw)
