"""The ``agrilogic sgg ...`` sub-commands: each takes the parsed arguments and returns an exit code.

The parser that routes to them is :mod:`perception.cli`, which imports this module only when a
sub-command runs. Bad input raises :class:`agrilogic.errors.InputError`, which
:func:`agrilogic.cli.exit_codes.run_command` prints as one line (exit 2). ``train``, ``predict``,
``eval --checkpoint`` and ``eval-coco`` need the ``perception`` extra: the modules of
:mod:`perception.model` import torch, so they are imported only when one of these commands runs.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path

from agrilogic.errors import InputError
from agrilogic.gates import AdmissionConfig
from agrilogic.scene import Scene, load_scene
from agrilogic.threads import check_threads
from perception.data.coco import drop_summary
from perception.data.convert import export_scenes, import_scenes
from perception.evaluate import EvalConfig, evaluate, recall_table, table6
from perception.graph import ground_truth, prediction_from_scene
from perception.image_io import checked_header
from perception.noise import perturb_scene, preset, scale_relations
from perception.relations import DepthView, check_source, load_camera, load_depth, resolve_source
from perception.shipped import model_tau_det, resolve_model

#: The largest ``scene.json`` beside an ``rgb.png`` read for its scene id [bytes].
MAX_SCENE_ID_FILE_BYTES = 16 << 20


# -- helpers ---------------------------------------------------------------------------------
def _threads(n: int | None) -> None:
    check_threads(n, "--threads")  # torch's thread pool crashes the process on a count far past the CPUs
    if n:
        import torch  # the perception extra, only for the commands that run a model

        torch.set_num_threads(n)


def _run_dir(spec: str | None) -> Path:
    return resolve_model(spec)


def _scenes_in(folder: str) -> list[Scene]:
    p = Path(folder)
    if not p.is_dir():
        raise InputError(folder, "not a folder of scene JSONs")
    return [load_scene(f) for f in sorted(p.glob("*.json"))]


def _write_scenes(scenes: Sequence[Scene | Mapping[str, object]], out: str) -> int:
    d = Path(out)
    d.mkdir(parents=True, exist_ok=True)
    for s in scenes:
        raw = s.to_json() if isinstance(s, Scene) else s
        (d / f"{raw['scene_id']}.json").write_text(json.dumps(raw, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {len(scenes)} scenes to {d}")
    return 0


# -- handlers --------------------------------------------------------------------------------
def cmd_train(args: argparse.Namespace) -> int:
    _threads(args.threads)
    from perception.model.runs import config_from_args  # imports torch (the perception extra)
    from perception.model.stages import stage_configs, train_stages  # imports torch (the perception extra)

    cfg = config_from_args(args)
    res = train_stages(cfg, resume=not args.no_resume, progress=not args.quiet, weights=args.weights)
    first, second = stage_configs(cfg)
    done = f"stage 1 {first.steps} steps, relation stage {res.step}/{second.steps}" if second else \
        f"step {res.step}/{first.steps}"
    last = f", last loss {res.losses[-1]:.4f}" if res.losses else " (already complete)"
    print(f"{cfg.name}: {done}{last}; checkpoint in {res.directory}")
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    cfg = EvalConfig(plus_one=args.plus_one, absent_as_zero=args.absent_as_zero)
    modes = [m.strip() for m in args.mode.split(",") if m.strip()]
    if args.pred_scenes or args.gt_scenes:
        if not (args.pred_scenes and args.gt_scenes):
            raise InputError("eval", "--pred-scenes and --gt-scenes go together")
        preds = {s.scene_id: s for s in _scenes_in(args.pred_scenes)}
        gts = _scenes_in(args.gt_scenes)
        missing = [g.scene_id for g in gts if g.scene_id not in preds]
        if missing:
            raise InputError(args.pred_scenes, f"no prediction for scene {missing[0]!r}")
        reports = [evaluate([ground_truth(g) for g in gts], [prediction_from_scene(preds[g.scene_id]) for g in gts],
                            m, cfg) for m in modes]
        out: dict[str, object] = {r.mode: r.to_json() for r in reports}
        text = table6(reports, label="scenes") + "\n\n" + recall_table(reports)
    else:
        if not (args.checkpoint and args.data):
            raise InputError("eval", "give --checkpoint and --data (or --pred-scenes and --gt-scenes)")
        _threads(args.threads)
        from perception.model.runs import evaluate_run  # imports torch (the perception extra)

        result = evaluate_run(_run_dir(args.checkpoint), args, modes, cfg)
        out = result.to_json()
        rows = list(result.reports)
        if result.ceiling is not None:  # the same K on the ground truth scored against itself
            rows.append(replace(result.ceiling, mode="ceiling (GT vs itself)"))
        text = table6(result.reports, baseline=result.baseline) + "\n\n" + recall_table(rows)
    print(json.dumps(out, indent=1) if args.json else text)
    return 0


def bundle_scene_id(image: Path) -> str | None:
    """The scene id of the sim bundle whose ``rgb.png`` ``image`` is (its ``scene.json`` beside it), else None.

    So that ``sgg predict BUNDLE/rgb.png`` names its scene as the bundle's ground truth does, and
    ``sgg eval --pred-scenes`` matches the two. A ``scene.json`` that cannot be read is no bundle.
    """
    beside = image.parent / "scene.json"
    if image.name != "rgb.png" or not beside.is_file() or beside.stat().st_size > MAX_SCENE_ID_FILE_BYTES:
        return None
    try:
        raw = json.loads(beside.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError, RecursionError):
        return None
    scene_id = raw.get("scene_id") if isinstance(raw, dict) and "sim" in raw else None
    return scene_id if isinstance(scene_id, str) and scene_id else None


def _depth_view(args: argparse.Namespace) -> DepthView | None:
    """The aligned depth image and intrinsics of ``sgg predict``: ``--depth`` and ``--camera``, or,
    with neither, a sim bundle's ``depth.npy`` and ``scene.json`` beside its ``rgb.png`` unless
    ``--relations learned`` (None: no depth image). Sets ``args.relations`` when it was not given
    (:func:`perception.relations.source.resolve_source`)."""
    if (args.depth is None) != (args.camera is None):
        raise InputError("--depth", "--depth and --camera go together")
    depth, camera = args.depth, args.camera
    image = Path(args.image)
    if depth is None and args.relations != "learned" and bundle_scene_id(image) is not None \
            and (image.parent / "depth.npy").is_file():
        depth, camera = image.parent / "depth.npy", image.parent / "scene.json"
    view = None if depth is None else DepthView.from_camera(load_depth(depth), load_camera(camera))
    args.relations = resolve_source(args.relations, view is not None)
    check_source(args.relations, view)
    return view


def cmd_predict(args: argparse.Namespace) -> int:
    view = _depth_view(args)  # bad depth or camera input is refused before the model loads
    checked_header(args.image)  # and an image past the bounds, or no image at all (the size from its header)
    _threads(args.threads)
    from perception.model.predict import Predictor, load_model  # imports torch (the perception extra)
    from perception.relations.scene import predict_scene  # imports torch (the perception extra)

    pixels = None
    if getattr(args, "pixel_objects", None) is not None:
        if args.relations == "learned":
            raise InputError("--pixel-objects", "added objects get their relations from the depth image: give "
                                                "--relations geometric or fused (the default with a depth image)")
        if view is None:
            raise InputError("--pixel-objects", "added objects are placed and related by the depth image: give "
                                                "--depth and --camera (or a sim bundle's rgb.png)")
        from perception.pixels.net import load as load_pixels

        pixels = load_pixels(Path(args.pixel_objects))
    run = _run_dir(args.checkpoint)
    model, _ = load_model(run, args.weights, args.device)
    gates = AdmissionConfig(args.tau_det if args.tau_det is not None else model_tau_det(run), args.k_rel)
    scene_id = getattr(args, "scene_id", None) or bundle_scene_id(Path(args.image))
    scene = predict_scene(Predictor(model, gates, name=run.name), args.image, scene_id, args.relations, view, pixels)
    text = json.dumps(scene, indent=1) + "\n"
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
        print(f"wrote {args.out}: {len(scene['objects'])} objects, {len(scene['relations'])} relations")
    else:
        sys.stdout.write(text)
    return 0


def cmd_seal(args: argparse.Namespace) -> int:
    """Record the sha256 of a model folder's weights and configuration in its ``digest.json``."""
    from perception.digest import DIGEST, ModelFileError, write_digest
    from perception.model.folder import open_model_folder  # imports torch (the perception extra)
    from perception.shipped import shipped_name

    folder = Path(args.folder)
    if not folder.is_dir():
        raise InputError(args.folder, "not a model folder")
    if shipped_name(folder) is not None:
        raise InputError(args.folder, "a shipped model: its digests are part of the package's code, not sealed")
    digest = write_digest(folder)
    try:
        opened = open_model_folder(folder)  # what was sealed must load: data only, a valid configuration
    except InputError as exc:
        (folder / DIGEST).unlink(missing_ok=True)
        raise ModelFileError(str(folder), f"not sealed: {exc.one_line()}") from None
    what = "weights and configuration" if opened.state is not None else "configuration (no checkpoint.pt)"
    print(f"sealed {folder / DIGEST}: {what}, " + ", ".join(f"{k} {v[:12]}..." for k, v in sorted(digest.items())))
    return 0


def cmd_import(args: argparse.Namespace) -> int:
    dropped: dict[str, int] = {}
    scenes = import_scenes(args, dropped)
    note = drop_summary(dropped)
    if note:  # never silently: how many annotations are not objects, and why
        print(f"agrilogic: note: {note}", file=sys.stderr)
    return _write_scenes(scenes, args.out)


def cmd_export(args: argparse.Namespace) -> int:
    where = export_scenes(args.target, _scenes_in(args.scenes), args.out, args.relationships)
    print(f"wrote {where}")
    return 0


def cmd_eval_coco(args: argparse.Namespace) -> int:
    _threads(args.threads)
    from perception.model.runs import eval_coco_run  # imports torch (the perception extra)

    res = eval_coco_run(_run_dir(args.checkpoint), args)
    if args.json:
        print(json.dumps(res.to_json(), indent=1))
    else:
        print(f"{res.num_images} images, {res.num_fruits} fruits: fruit mAP@0.5 {res.map50:.3f}, "
              f"colour accuracy {res.colour_accuracy:.3f} on {res.matched_fruits} matched fruits")
    return 0


def cmd_perturb(args: argparse.Namespace) -> int:
    model = scale_relations(preset(args.preset), args.relation_quality)
    scenes = [perturb_scene(s, model, args.seed + k) for k, s in enumerate(_scenes_in(args.scenes))]
    return _write_scenes(scenes, args.out)
