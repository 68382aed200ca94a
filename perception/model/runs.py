"""What the CLI asks of the model layer: configs from flags, evaluating a run, eval-coco."""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path

from agrilogic.errors import InputError
from perception.data.coco import drop_summary, read_coco
from perception.data.laboro import CLASS_MAP, PLACEHOLDERS
from perception.data.scenes import Sample, load_samples
from perception.evaluate import EvalConfig
from perception.graph import default_vocab, ground_truth
from perception.model.detector import DetectorConfig
from perception.model.evaluation import CocoEvaluation, ModelEvaluation, evaluate_coco, evaluate_model
from perception.model.freq_bias import frequency_bias
from perception.model.motifs import MotifsConfig
from perception.model.predict import Predictor, load_model
from perception.model.sgg import ModelConfig
from perception.model.train import TrainConfig, small_config


def profile_config(profile: str, name: str, data: str) -> TrainConfig:
    """The three documented profiles: ``cpu`` (default), ``paper`` (Table 1), ``tiny`` (smoke tests)."""
    if profile == "tiny":
        return small_config(name, data, steps=20, min_size=128, max_size=160, batch_size=1, lr=0.01, warmup=0)
    if profile == "paper":
        model = ModelConfig(detector=DetectorConfig(backbone="resnet50"),
                            motifs=MotifsConfig(hidden=512, embed=200, pos=128, pair=4096))
        return TrainConfig(name=name, data=data, steps=40000, batch_size=16, lr=0.015, warmup=500, model=model)
    # ImageNet-pretrained EfficientNet-Lite0 with its first 11 blocks frozen and cached (docs/perception.md):
    # the neck, the heads and Motifs train jointly in 1200 steps of 4 images (~50 min on 2 cores, --threads 1)
    # inference: detections down to score 0.01 (the FACTs' threshold is the gate's tau_det), the best 40 of them
    # the objects, every ordered pair of them scored (no rel_candidates cap: see perception/model/sgg.py)
    cpu = ModelConfig(detector=DetectorConfig(backbone="efficientnet_lite0", representation=512, box_batch=256,
                                              score_thresh=0.01, detections_per_img=100),
                      motifs=MotifsConfig(rect_channels=32), max_pairs=128)
    # then 400 steps of the relation stage (perception/model/stages.py), in the same command
    return TrainConfig(name=name, data=data, steps=1200, batch_size=4, lr=0.01, warmup=100, checkpoint_every=100,
                       model=cpu, relation_stage=400)


def config_from_args(args: argparse.Namespace) -> TrainConfig:
    cfg = profile_config(args.profile, args.name, args.data)
    det = cfg.model.detector
    det = replace(det, backbone=args.backbone or det.backbone, min_size=args.min_size or det.min_size,
                  max_size=args.max_size or det.max_size)
    if args.backbone and args.backbone != cfg.model.detector.backbone and not (args.min_size or args.max_size):
        det = replace(det, min_size=None, max_size=None)  # the new backbone's default input size
    changes = {
        "data_format": args.format, "images_dir": args.images, "relationships_dir": args.relationships,
        "seed": args.seed, "checkpoint_every": args.checkpoint_every or cfg.checkpoint_every,
        "out_dir": args.out, "device": args.device,
        "train_split": None if args.all_splits else "train",
        "model": replace(cfg.model, detector=det),
    }
    if args.detector_only:
        changes["relations"] = False
    if getattr(args, "freeze_detector", False):
        changes["freeze_detector"] = True
    if getattr(args, "relation_balance", None) is not None:
        if not (math.isfinite(args.relation_balance) and 0 <= args.relation_balance <= 4):
            raise InputError("--relation-balance", f"must be in [0, 4], got {args.relation_balance}")
        changes["relation_balance"] = args.relation_balance
    if getattr(args, "pair_label", None) is not None:
        changes["pair_label"] = args.pair_label
    if getattr(args, "relation_stage", None) is not None:
        if args.relation_stage < 0:
            raise InputError("--relation-stage", f"must be >= 0 steps, got {args.relation_stage}")
        changes["relation_stage"] = args.relation_stage
    for flag, key in (("steps", "steps"), ("batch_size", "batch_size"), ("lr", "lr")):
        if getattr(args, flag) is not None:
            changes[key] = getattr(args, flag)
    if args.batch_size is not None and args.lr is None:
        changes["lr"] = 0.015 * args.batch_size / 16
    return replace(cfg, **changes)


def _samples(args: argparse.Namespace, split: str | None) -> list[Sample]:
    return load_samples(args.data, args.format, split, args.images, args.relationships)


def evaluate_run(run: Path, args: argparse.Namespace, modes: list[str], config: EvalConfig) -> ModelEvaluation:
    """Evaluate a run folder on ``args.data`` (split ``args.split``), with the frequency baseline."""
    model, meta = load_model(run, args.weights, args.device)
    samples = _samples(args, None if args.split == "all" else args.split)
    bias = None
    if not args.no_baseline:
        vocab = default_vocab()
        train = _samples(args, "train") or samples
        bias = frequency_bias([ground_truth(s.scene) for s in train], len(vocab.classes), len(vocab.predicates))
    return evaluate_model(Predictor(model, name=run.name), samples, modes, bias, config, progress=True)


def eval_coco_run(run: Path, args: argparse.Namespace) -> CocoEvaluation:
    """Fruit mAP@0.5 and colour accuracy on a COCO fruit set (Laboro class names by default)."""
    model, _ = load_model(run, args.weights, args.device)
    dropped: dict[str, int] = {}
    scenes = read_coco(args.annotations, category_map=CLASS_MAP, ignore_categories=PLACEHOLDERS, dropped=dropped)
    note = drop_summary(dropped)
    if note:  # never silently: how many annotations are not objects, and why
        print(f"agrilogic: note: {note}", file=sys.stderr)
    if args.limit:
        scenes = scenes[: args.limit]
    samples = [Sample(Path(args.images) / str(s.extras["image"]), s) for s in scenes]
    return evaluate_coco(Predictor(model, name=run.name), samples, progress=True)
