"""Relation sources (issue #27, lever 1): collect RGB-D frames of a campaign, calibrate the fused
source, and score every source (SGDet R@50 per predicate against its ceiling; fruit recall by
visible-fraction band).

Usage (``MUJOCO_GL=egl``, from the repository root):

  python benchmarks/sgg_relations.py collect GT_RUN DATA   # re-render each trial: rgb, depth, gt, raw model output
  python benchmarks/sgg_relations.py calibrate DATA [--write]   # fit perception/relations/fused.json on DATA
  python benchmarks/sgg_relations.py eval DATA [--json]
  python benchmarks/sgg_relations.py latency DATA [--frames 8] [--pixel-objects MODEL]   # SGDet + gates per image

GT_RUN is a ``campaign --perception gt`` run (its ``trials.jsonl`` names each trial's canopy:
seed, scenario, variant, cart stop); ``collect`` rebuilds each trial's scene as the campaign did
with the campaign's arms (hidden from the camera; the frame is checked against the run's
``rgb.png``), runs the shipped model once (raw SGDet: every detection and pair) and keeps
``DATA/<pair>/{rgb.png, depth.npy, gt.json, raw.npz}``. Calibrate on the validation seed
(campaign seed 1) only; report on the test seed (0). The decisions from each source:
``benchmarks/sgg_relations_decisions.py``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

BANDS = ((0.0, 0.25), (0.25, 0.5), (0.5, 1.01))


def _pairs(run: Path) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for line in (run / "trials.jsonl").read_text(encoding="utf-8").splitlines():
        if line.strip():
            rec = json.loads(line)
            out.setdefault(rec["config"]["pair"], rec)
    return dict(sorted(out.items()))


def collect(run: Path, data: Path, limit: int | None) -> int:
    from PIL import Image

    from agrilogic.eval.trial.resources import robot_arms
    from agrilogic.sim.bundle import build_scene
    from perception.model.predict import Predictor, load_model
    from perception.model.tensors import load_image
    from perception.shipped import model_tau_det, resolve_model

    model_dir = resolve_model(None)
    model, _ = load_model(model_dir)  # torch before the first EGL render (agrilogic/eval/trial/run.py)
    predictor = Predictor(model, name=model_dir.name)
    trial = json.loads((run / "campaign.json").read_text(encoding="utf-8"))["trial"]
    arms = None  # the campaign's arms are in the MuJoCo model (hidden from the camera, but they settle the canopy)
    if trial.get("arms", "robot") == "robot":
        tilts = trial.get("tool_tilts_deg")
        arms = robot_arms(trial.get("robot"), str(trial.get("push_direction", "clearing")),
                          None if tilts is None else tuple(float(t) for t in tilts))
    times = []
    for k, (pair, rec) in enumerate(_pairs(run).items()):
        if limit is not None and k >= limit:
            break
        folder = data / pair
        if (folder / "raw.npz").is_file() or (folder / "differs.txt").is_file():
            continue
        folder.mkdir(parents=True, exist_ok=True)
        gt = rec["scene"]["ground_truth"]
        sim = gt["sim"]
        scene = build_scene(int(sim["seed"]), str(sim["scenario"]), int(sim["width"]), int(sim["height"]),
                            int(sim["variant"]), arms=str(trial.get("arms", "robot")),
                            robot=None if arms is None else arms.mjcf, gate=None if arms is None else arms.gate,
                            placement_m=tuple(float(v) for v in sim["placement_m"]))
        try:
            rgb, depth = scene.obs.rgb, scene.obs.depth_m.astype(np.float32)
        finally:
            scene.close()
        logged = run / str(rec["scene"]["image"])
        if logged.is_file() and not np.array_equal(np.asarray(Image.open(logged).convert("RGB")), rgb):
            # the logged ground truth is the campaign frame's, not this one's: the frame is left out
            (folder / "differs.txt").write_text("the re-rendered frame differs from the campaign's rgb.png\n")
            print(f"{pair}: the re-rendered frame differs from the campaign's rgb.png: left out", flush=True)
            continue
        Image.fromarray(rgb).save(folder / "rgb.png")
        np.save(folder / "depth.npy", depth)
        (folder / "gt.json").write_text(json.dumps(gt), encoding="utf-8")
        t0 = time.perf_counter()
        raw = predictor.raw(load_image(folder / "rgb.png"), "sgdet")
        times.append(time.perf_counter() - t0)
        np.savez(folder / "raw.npz", **raw)
        (folder / "sgdet_s.txt").write_text(f"{times[-1]:.4f}\n", encoding="utf-8")
        print(f"{pair}: {len(raw['labels'])} detections, sgdet {times[-1]:.2f} s", flush=True)
    print(f"tau_det of the model: {model_tau_det(model_dir)}; sgdet mean {np.mean(times) if times else 0:.2f} s")
    return 0


def _load(data: Path) -> list[tuple[str, Any, Any, Any]]:
    from perception.graph import ground_truth
    from perception.model.predict import as_prediction
    from perception.relations.depth import DepthView

    out = []
    for folder in sorted(p for p in data.iterdir() if (p / "raw.npz").is_file()):
        gt_raw = json.loads((folder / "gt.json").read_text(encoding="utf-8"))
        with np.load(folder / "raw.npz") as z:
            raw = {k: z[k] for k in z.files}
        pred = as_prediction(raw, str(gt_raw["scene_id"]))
        view = DepthView.from_camera(np.load(folder / "depth.npy"), gt_raw["camera"])
        out.append((folder.name, gt_raw, ground_truth(gt_raw), (pred, view)))
    return out


def _labels(gt: Any, pred: Any, n_r: int) -> np.ndarray:
    """(N, N, |R|) 1 where the matched GT objects hold the predicate (same class required)."""
    from perception.objects_eval import match_objects

    n = len(pred.labels)
    y = np.zeros((n, n, n_r))
    g_of = {d: g for g, d in match_objects(gt, pred).items() if gt.labels[g] == pred.labels[d]}
    rel = {(int(s), int(o), int(r)) for s, o, r in gt.relations}
    for a, ga in g_of.items():
        for b, gb in g_of.items():
            if a != b:
                for r in range(n_r):
                    y[a, b, r] = (ga, gb, r) in rel
    return y


def calibrate(data: Path, write: bool, tau_det: float, label: str) -> int:
    from perception.graph import default_vocab
    from perception.relations.fused import WEIGHTS_FILE, FusedWeights, best_threshold, features, fit
    from perception.relations.geometric import relation_evidence
    from perception.relations.source import learned_matrix

    vocab = default_vocab()
    n_r = len(vocab.predicates)
    xs: list[list[np.ndarray]] = [[] for _ in range(n_r)]
    ys: list[list[np.ndarray]] = [[] for _ in range(n_r)]
    items = _load(data)
    for _, _, gt, (pred, view) in items:
        classes = [vocab.classes[int(c)] for c in pred.labels]
        ev = relation_evidence(pred.boxes, classes, view, pred.scores >= tau_det)
        x = features(ev, learned_matrix(pred, n_r), vocab.predicates, np.array([c == "fruit" for c in classes]))
        y = _labels(gt, pred, n_r)
        both = ev.active[:, None] & ev.active[None, :] & ~np.eye(len(classes), dtype=bool)
        for r in range(n_r):
            xs[r].append(x[both][:, r, :])
            ys[r].append(y[both][:, r])
    weights, thresholds = {}, {}
    for r, name in enumerate(vocab.predicates):
        x, y = np.concatenate(xs[r]), np.concatenate(ys[r])
        weights[name] = fit(x, y)
        thresholds[name] = best_threshold(1.0 / (1.0 + np.exp(-(x @ np.asarray(weights[name])))), y)
        print(f"{name}: {int(y.sum())} positive of {len(y)} pairs; weights "
              + ", ".join(f"{w:+.3f}" for w in weights[name]) + f"; threshold {thresholds[name]:.3f}")
    fw = FusedWeights(weights, 0.5, thresholds)
    text = json.dumps(fw.to_json({"calibrated_on": f"{len(items)} frames of {label} (benchmarks/sgg_relations.py "
                                                     "calibrate)", "tau_det": tau_det}), indent=1) + "\n"
    if write:
        WEIGHTS_FILE.write_text(text, encoding="utf-8")
        print(f"wrote {WEIGHTS_FILE}")
    else:
        print(text)
    return 0


def evaluate_sources(data: Path, sources: list[str], tau_det: float, as_json: bool) -> int:
    from perception.evaluate import evaluate
    from perception.graph import Prediction, default_vocab
    from perception.model.evaluation import ground_truth_as_prediction
    from perception.objects_eval import match_objects
    from perception.relations.source import apply_source

    vocab = default_vocab()
    items = _load(data)
    gts = [gt for _, _, gt, _ in items]
    out: dict[str, Any] = {"frames": len(items)}
    for source in sources:
        preds, wall, cpu = [], [], []
        for _, _, _, (p, v) in items:
            t0, c0 = time.perf_counter(), time.process_time()
            preds.append(apply_source(p, source, v, tau_det))
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        rep = evaluate(gts, preds, "sgdet").relations
        out[source] = {"R@50": rep.recall[50], "per_predicate_R@50": rep.per_predicate[50],
                       "seconds_per_frame": float(np.median(wall)) if wall else 0.0,
                       "cpu_seconds_per_frame": float(np.median(cpu)) if cpu else 0.0,
                       "cpu_seconds_max": float(np.max(cpu)) if cpu else 0.0}
    perfect = [ground_truth_as_prediction(g, len(vocab.predicates), len(vocab.colours)) for g in gts]
    ceil = evaluate(gts, perfect, "sgdet").relations
    out["ceiling"] = {"R@50": ceil.recall[50], "per_predicate_R@50": ceil.per_predicate[50]}
    fruit = vocab.class_index("fruit")
    bands = {f"{lo:g}-{min(hi, 1):g}": [0, 0] for lo, hi in BANDS}  # [found, total]
    for _, gt_raw, gt, (pred, _) in items:
        keep = np.flatnonzero((pred.labels == fruit) & (pred.scores >= tau_det))
        sub = Prediction(pred.image_id, pred.boxes[keep], pred.labels[keep], pred.scores[keep], np.zeros((0, 2)),
                         np.zeros((0, len(vocab.predicates))))
        found = match_objects(gt, sub)
        for g, obj in enumerate(gt_raw["objects"]):
            if obj["class"] != "fruit":
                continue
            vf = float(obj.get("visible_fraction", 1.0))
            for (lo, hi), key in zip(BANDS, bands, strict=True):
                if lo <= vf < hi:
                    bands[key][1] += 1
                    bands[key][0] += g in found
    out["fruit_recall_by_visible_fraction"] = {k: {"found": f, "total": t, "recall": f / max(1, t)}
                                               for k, (f, t) in bands.items()}
    if as_json:
        print(json.dumps(out, indent=1))
        return 0
    preds_ = vocab.predicates
    print(f"{len(items)} frames, SGDet R@50 (graph constraint), tau_det {tau_det} for the geometry")
    print("| source | R@50 | " + " | ".join(preds_) + " | relation stage [s/frame, median wall / CPU / max CPU] |")
    print("|---|---:|" + "---:|" * len(preds_) + "---:|")
    for key in [*sources, "ceiling"]:
        row = out[key]
        per = [row["per_predicate_R@50"].get(p) for p in preds_]
        cells = " | ".join("-" if v is None else f"{100 * v:.1f}" for v in per)
        cost = (f"{row['seconds_per_frame']:.3f} / {row['cpu_seconds_per_frame']:.3f} / {row['cpu_seconds_max']:.3f}"
                if "seconds_per_frame" in row else "-")
        print(f"| {key} | {100 * row['R@50']:.1f} | {cells} | {cost} |")
    for k, v in out["fruit_recall_by_visible_fraction"].items():
        print(f"fruit recall, visible fraction {k}: {v['found']}/{v['total']} = {v['recall']:.2f}")
    return 0


def latency(data: Path, frames: int, tau_det: float, pixel_objects: Path | None = None) -> int:
    """SGDet + gates per image with each relation source: wall and process CPU time [s], one torch thread;
    with ``pixel_objects`` (a pixel model) also ``fused`` with the objects it adds (``--pixel-objects``)."""
    import torch

    from agrilogic.gates import AdmissionConfig
    from perception.model.predict import Predictor, load_model
    from perception.relations.depth import DepthView
    from perception.relations.scene import predict_scene
    from perception.shipped import resolve_model

    torch.set_num_threads(1)
    model_dir = resolve_model(None)
    model, _ = load_model(model_dir)
    predictor = Predictor(model, AdmissionConfig(tau_det=tau_det), name=model_dir.name)  # the campaign's gates
    folders = sorted(p for p in data.iterdir() if (p / "raw.npz").is_file())[:frames]
    rows: dict[str, list[tuple[float, float]]] = {s: [] for s in ("learned", "geometric", "fused")}
    pixels = None
    if pixel_objects is not None:
        from perception.pixels.net import load

        pixels = load(pixel_objects)
        rows["fused + pixel objects"] = []
    for folder in folders:
        gt = json.loads((folder / "gt.json").read_text(encoding="utf-8"))
        view = DepthView.from_camera(np.load(folder / "depth.npy"), gt["camera"])
        for source in rows:
            t0, c0 = time.perf_counter(), time.process_time()
            with_pixels = source == "fused + pixel objects"
            predict_scene(predictor, folder / "rgb.png", str(gt["scene_id"]), "fused" if with_pixels else source,
                          view, pixels if with_pixels else None)
            rows[source].append((time.perf_counter() - t0, time.process_time() - c0))
    print(f"{len(folders)} images 640x360, SGDet + gates, one torch thread; load average "
          f"{os.getloadavg()[0]:.1f} at the end")
    print("| relations | wall median [s] | wall max [s] | CPU median [s] | CPU max [s] |\n|---|---:|---:|---:|---:|")
    for source, vals in rows.items():
        w, c = np.array([v[0] for v in vals]), np.array([v[1] for v in vals])
        print(f"| {source} | {np.median(w):.3f} | {w.max():.3f} | {np.median(c):.3f} | {c.max():.3f} |")
    return 0


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("collect")
    p.add_argument("run", type=Path)
    p.add_argument("data", type=Path)
    p.add_argument("--limit", type=int)
    p = sub.add_parser("calibrate")
    p.add_argument("data", type=Path)
    p.add_argument("--write", action="store_true")
    p.add_argument("--label", default=None, help="what the frames are, for fused.json (default: DATA's name)")
    p.add_argument("--tau-det", type=float, default=0.5)
    p = sub.add_parser("eval")
    p.add_argument("data", type=Path)
    p.add_argument("--sources", default="learned,geometric,fused")
    p.add_argument("--tau-det", type=float, default=0.5)
    p.add_argument("--json", action="store_true")
    p = sub.add_parser("latency")
    p.add_argument("data", type=Path)
    p.add_argument("--frames", type=int, default=8)
    p.add_argument("--tau-det", type=float, default=0.5)
    p.add_argument("--pixel-objects", type=Path, default=None, metavar="MODEL",
                   help="also time fused with the objects a pixel model adds")
    args = ap.parse_args(argv)
    if args.cmd == "collect":
        return collect(args.run, args.data, args.limit)
    if args.cmd == "latency":
        return latency(args.data, args.frames, args.tau_det, args.pixel_objects)
    if args.cmd == "calibrate":
        return calibrate(args.data, args.write, args.tau_det, args.label or args.data.name)
    return evaluate_sources(args.data, args.sources.split(","), args.tau_det, args.json)


if __name__ == "__main__":
    sys.exit(main())
