"""``agrilogic sgg ...``: train, evaluate, predict, seal, import, export, eval-coco, perturb.

``add_sgg_parser(subparsers)`` registers the ``sgg`` command and routes each sub-command to its
handler in :mod:`perception.commands`, imported only when a sub-command runs (building the
parser, at every ``agrilogic`` start-up, stays light). :func:`main` runs the same commands standalone
(``python -m perception.cli sgg ...``) with the main CLI's error mapping
(:func:`agrilogic.cli.exit_codes.run_command`: bad input is one line on stderr, exit 2).
The torch-based commands import torch only when they run.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from types import ModuleType

from agrilogic.cli.dispatch import Lazy
from agrilogic.cli.exit_codes import run_parser
from perception.model.backbones import BACKBONES

PROFILES = ("cpu", "paper", "tiny")
FORMATS = ("coco", "vg", "sggbench", "laboro")


def _commands() -> ModuleType:
    # loaded on dispatch, so a command pays only for its own imports
    from perception import commands

    return commands


def _add_model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--checkpoint", default=None, metavar="DIR_OR_NAME",
                   help="a training run folder, a shipped model's name (sim-motifs, the default: trained on "
                        "the project's simulated canopies) or a run NAME under ~/.cache/agrilogic/models/")
    p.add_argument("--weights", metavar="FILE", help="user weights (.pt state dict) loaded over the checkpoint")
    p.add_argument("--threads", type=int, default=None,
                   help="torch CPU threads, at most the CPUs of this machine (default: torch's choice)")
    p.add_argument("--device", default="cpu", help="cpu (default), cuda, cuda:N or auto")


def _add_gate_options(p: argparse.ArgumentParser, model: bool = False) -> None:
    p.add_argument("--tau-det", type=float, default=None if model else 0.05, metavar="S",
                   help="drop objects below score S (default: the model's operating point, chosen on validation "
                        "trials (sim-motifs: 0.5), else 0.05 as the paper's Table 1)" if model else
                        "drop objects below score S (0.05)")
    p.add_argument("--k-rel", type=int, default=100, metavar="K", help="keep the top K relations (100)")


def add_sgg_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:  # type: ignore[type-arg]
    """Register ``sgg train|eval|predict|seal|import|export|eval-coco|perturb``."""
    sgg: argparse.ArgumentParser = subparsers.add_parser(
        "sgg", help="the scene-graph generator (Neural Motifs): train, evaluate, predict",
        description="Perception: images -> scene graphs in the core format (Section 3.2).")
    sub = sgg.add_subparsers(dest="sgg_command", metavar="SGG_COMMAND", required=True)

    p = sub.add_parser("train", help="train (or resume) a model; checkpoints under ~/.cache/agrilogic/models/NAME",
                       description="Deterministic, resumable training with a progress bar; a config.json is "
                                   "written beside checkpoint.pt.")
    p.add_argument("--data", required=True, help="scenes folder, COCO file, VG-h5 folder or Laboro folder")
    p.add_argument("--format", default="auto", choices=("auto", "scenes", "coco", "vg", "laboro"))
    p.add_argument("--images", help="images folder (COCO / VG)")
    p.add_argument("--relationships", help="per-image relationship JSONs (COCO)")
    p.add_argument("--name", default="sgg", help="run name (default folder ~/.cache/agrilogic/models/NAME)")
    p.add_argument("--out", help="run folder (overrides the default location)")
    p.add_argument("--profile", choices=PROFILES, default="cpu",
                   help="cpu: ImageNet-pretrained EfficientNet-Lite0-FPN at 360/640 (default); "
                        "paper: ResNet-50-FPN at 600/1000, Table 1's schedule; tiny: a smoke-test model")
    p.add_argument("--backbone", choices=BACKBONES, help="override the profile's backbone (cpu: efficientnet_lite0)")
    p.add_argument("--min-size", type=int, help="network input shorter side [px]")
    p.add_argument("--max-size", type=int, help="network input longer side [px]")
    p.add_argument("--steps", type=int, help="training iterations")
    p.add_argument("--batch-size", type=int, help="images per step")
    p.add_argument("--lr", type=float, help="learning rate (default 0.015 x batch / 16, Table 1)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--checkpoint-every", type=int, default=None, metavar="N",
                   help="save a resumable checkpoint every N steps (cpu profile: 100, others: 500)")
    p.add_argument("--detector-only", action="store_true",
                   help="no relation head (data without relations, e.g. the laboro-fruit model)")
    p.add_argument("--freeze-detector", action="store_true",
                   help="a second stage: keep the detector of --weights as it is and train Motifs, the relation "
                        "and the colour heads on its features")
    p.add_argument("--relation-balance", type=float, default=None, metavar="ALPHA",
                   help="weight predicate r's loss by (n_max / n_r) ** ALPHA over the training split's counts "
                        "(0: unweighted, the default; 1: inverse frequency)")
    p.add_argument("--pair-label", choices=("random", "rarest"), default=None,
                   help="the training label of a pair with several predicates: one at random (default) or its "
                        "rarest in the training split")
    p.add_argument("--relation-stage", type=int, default=None, metavar="STEPS",
                   help="then STEPS of a second stage in the same command: the detector frozen, the relations "
                        "trained with --pair-label rarest and --relation-balance 0.5 (cpu profile: 400; 0: none). "
                        "Stage 1 is kept in RUN/detector/, the final model in RUN/")
    p.add_argument("--all-splits", action="store_true", help="train on every sample (no held-out split)")
    p.add_argument("--no-resume", action="store_true", help="start over even if a checkpoint exists")
    p.add_argument("--weights", metavar="FILE", help="initial weights (.pt) for a fresh run")
    p.add_argument("--threads", type=int, default=None, help="torch CPU threads, at most the CPUs of this machine")
    p.add_argument("--device", default="auto", help="auto (CUDA when available; default), cpu, cuda, cuda:N")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=Lazy(_commands, "cmd_train"))

    p = sub.add_parser("eval", help="PredCls/SGCls/SGDet R@K, mR@K, mAP, OCA, attributes (Table 6)",
                       description="Evaluate a checkpoint on a dataset split, or score scene-graph JSONs "
                                   "(--pred-scenes) against ground-truth ones (--gt-scenes).")
    p.add_argument("--checkpoint", metavar="DIR_OR_NAME", help="a training run folder or name")
    p.add_argument("--weights", metavar="FILE")
    p.add_argument("--data", help="dataset to evaluate on (with --checkpoint)")
    p.add_argument("--format", default="auto", choices=("auto", "scenes", "coco", "vg", "laboro"))
    p.add_argument("--images")
    p.add_argument("--relationships")
    p.add_argument("--split", default="test", choices=("train", "val", "test", "all"))
    p.add_argument("--mode", default="predcls,sgcls,sgdet", help="comma-separated modes")
    p.add_argument("--no-baseline", action="store_true", help="skip the frequency-only baseline")
    p.add_argument("--pred-scenes", metavar="DIR", help="predicted core scenes (*.json) to score")
    p.add_argument("--gt-scenes", metavar="DIR", help="ground-truth core scenes, matched by scene_id")
    p.add_argument("--absent-as-zero", action="store_true",
                   help="count predicates absent from the split as recall 0 in mR (SGG-Benchmark)")
    p.add_argument("--plus-one", action="store_true", help="maskrcnn-benchmark's inclusive-pixel IoU")
    p.add_argument("--json", action="store_true", help="print the full report as JSON")
    p.add_argument("--threads", type=int, default=None, help="torch CPU threads, at most the CPUs of this machine")
    p.add_argument("--device", default="cpu", help="cpu (default), cuda, cuda:N or auto")
    p.set_defaults(func=Lazy(_commands, "cmd_eval"))

    p = sub.add_parser("predict", help="image -> scene JSON in the core format, through the gates",
                       description="SGDet on one image; the output feeds 'agrilogic facts|plan'.")
    p.add_argument("image")
    _add_model_options(p)
    _add_gate_options(p, model=True)
    p.add_argument("--out", help="write the scene here (default: standard output)")
    p.add_argument("--scene-id", metavar="ID", help="the predicted scene's id (default: the sim bundle's scene_id "
                                                    "when IMAGE is a bundle's rgb.png, else the image's file stem)")
    p.add_argument("--relations", choices=("learned", "geometric", "fused"), default=None,
                   help="where the relations come from: learned (the model's head, RGB only), geometric (the "
                        "predicted boxes and the aligned depth image) or fused (both, calibrated on validation "
                        "trials); geometric and fused need the depth image. Default: fused when there is one "
                        "(--depth and --camera, or IMAGE is a sim bundle's rgb.png beside its depth.npy and "
                        "scene.json), else learned; docs/perception.md")
    p.add_argument("--pixel-objects", metavar="MODEL", default=None,
                   help="add the hidden fruits and leaves that a per-pixel classifier finds and the detector "
                        "missed, with relations from the depth image (MODEL from 'agrilogic sim pixel-model'; "
                        "needs the depth image; docs/perception.md \"Objects from pixels\")")
    p.add_argument("--depth", metavar="FILE",
                   help="the depth image aligned with IMAGE: .npy in metres or 16-bit .png in millimetres "
                        "(default for a sim bundle's rgb.png: its depth.npy)")
    p.add_argument("--camera", metavar="FILE",
                   help="JSON with the intrinsics fx, fy, cx, cy [px]: a scene with a camera block (a sim "
                        "bundle's scene.json) or a bare object")
    p.set_defaults(func=Lazy(_commands, "cmd_predict"))

    p = sub.add_parser("seal", help="record the sha256 of a model folder's weights and config (digest.json)",
                       description="A model folder is loaded only when its checkpoint.pt and config.json match "
                                   "their digest (digest.json; a shipped model's is in the package's code). "
                                   "'sgg train' writes it; seal a folder you made otherwise and trust. The folder "
                                   "must load: a valid configuration and weights that are tensor data only.")
    p.add_argument("folder", help="the model folder (config.json, and checkpoint.pt unless --weights is used)")
    p.set_defaults(func=Lazy(_commands, "cmd_seal"))

    p = sub.add_parser("import", help="convert COCO / VG-h5 / SGG-Benchmark predictions / Laboro into core scenes",
                       description="Writes one core scene JSON per image into --out.")
    p.add_argument("source", choices=FORMATS)
    p.add_argument("input", help="COCO instances file, VG folder, custom_prediction.json or Laboro folder")
    p.add_argument("--out", required=True, help="folder for the scene JSONs")
    p.add_argument("--relationships", help="COCO: per-image relationship JSONs")
    p.add_argument("--info", help="sggbench: custom_data_info.json (default: beside the prediction)")
    p.add_argument("--images", help="sggbench: folder of the images (for their sizes)")
    p.add_argument("--image-size", metavar="WxH", help="sggbench: one size for every image")
    p.add_argument("--box-frame", choices=("resized", "original"), default="resized",
                   help="sggbench: boxes in the network's 600/1000 frame (default) or in image pixels")
    p.add_argument("--split", default=None, help="laboro: train or valid; vg: train/val/test")
    _add_gate_options(p)
    p.set_defaults(func=Lazy(_commands, "cmd_import"))

    p = sub.add_parser("export", help="write core scenes as COCO (+relationships) / VG-h5 / SGG-Benchmark / Laboro",
                       description="Reads every *.json core scene of SCENES.")
    p.add_argument("target", choices=FORMATS)
    p.add_argument("scenes", help="folder of core scene JSONs")
    p.add_argument("--out", required=True, help="output file (coco, laboro) or folder (vg, sggbench)")
    p.add_argument("--relationships", help="coco: folder for the per-image relationship JSONs")
    p.set_defaults(func=Lazy(_commands, "cmd_export"))

    p = sub.add_parser("eval-coco", help="fruit mAP@0.5 and colour accuracy on a COCO-format fruit set",
                       description="Laboro class mapping by default (b_fully_ripened/b_half_ripened/b_green).")
    _add_model_options(p)
    p.add_argument("--images", required=True, help="folder of the images")
    p.add_argument("--annotations", required=True, help="COCO instances JSON")
    p.add_argument("--limit", type=int, help="evaluate the first N images only")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=Lazy(_commands, "cmd_eval_coco"))

    p = sub.add_parser("perturb", help="the perception error model: ground-truth scenes -> imperfect ones",
                       description="Seeded misses, false positives, confusions, box noise and scores.")
    p.add_argument("scenes", help="folder of ground-truth core scene JSONs")
    p.add_argument("--out", required=True)
    p.add_argument("--preset", default="paper_sgdet", help="perfect, mild, paper_predcls, paper_sgcls, paper_sgdet")
    p.add_argument("--relation-quality", type=float, default=1.0,
                   help="scale the relation miss/false-positive rates (0 = none, 2 = double)")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=Lazy(_commands, "cmd_perturb"))
    return sgg


def main(argv: Sequence[str] | None = None) -> int:
    """Standalone entry point with the main CLI's error handling (exit 2 for bad input)."""
    parser = argparse.ArgumentParser(prog="agrilogic")
    add_sgg_parser(parser.add_subparsers(dest="command", required=True))
    return run_parser(parser, argv)


if __name__ == "__main__":
    raise SystemExit(main())
