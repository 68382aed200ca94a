"""Decisions from each relation source (issue #27, lever 1), against the ground truth's.

Usage (``MUJOCO_GL=egl``, from the repository root; DATA from ``benchmarks/sgg_relations.py collect``):

  python benchmarks/sgg_relations_decisions.py replan DATA GT_RUN [--out FILE]   # without re-rendering
  python benchmarks/sgg_relations_decisions.py agree SGG_RUN GT_RUN   # two campaigns, also on identical frames

``replan`` re-plans every collected frame with each source (a campaign ``--perception sgg
--relations X`` without the render and the network); ``agree`` compares a live sgg campaign with
the gt campaign of the same trials.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np
from sgg_relations import _load


def agree(sgg_run: Path, gt_run: Path) -> int:
    """Decision agreement (task, target, cooperation) of an sgg campaign with the same trials' gt
    campaign, per planner: on every paired trial, and on those whose two frames are identical
    (two campaigns of one seed do not always render a trial's canopy alike; such a pair compares
    decisions on two different scenes)."""
    from PIL import Image

    from agrilogic.eval.records.log import truth_ids, truth_target

    def records(run: Path) -> dict[tuple[str, str], dict[str, Any]]:
        out = {}
        for line in (run / "trials.jsonl").read_text(encoding="utf-8").splitlines():
            if line.strip():
                rec = json.loads(line)
                out[(rec["config"]["pair"], rec["config"].get("label", rec["config"]["planner"]))] = rec
        return out

    def decision(rec: dict[str, Any]) -> tuple[str, Any, bool] | None:
        plan = rec.get("plan")
        if plan is None:
            return None
        return str(plan["task"]), truth_target(plan.get("target_id"), truth_ids(rec)), bool(plan["cooperation"])

    def same_frame(pair: str) -> bool:
        a, b = sgg_run / "trials" / pair / "rgb.png", gt_run / "trials" / pair / "rgb.png"
        return a.is_file() and b.is_file() and np.array_equal(np.asarray(Image.open(a)), np.asarray(Image.open(b)))

    sgg, gt = records(sgg_run), records(gt_run)
    frames = {pair: same_frame(pair) for pair, _ in sgg}
    print(f"{sgg_run} against {gt_run}: {sum(frames.values())} of {len(frames)} trials with identical frames")
    print("| planner | trials | decision | task | target | cooperation | decision, identical frames |\n"
          "|---|---:|---:|---:|---:|---:|---:|")
    for label in sorted({k[1] for k in sgg}):
        keys = [k for k in sorted(sgg) if k[1] == label and k in gt]
        pairs = [(decision(sgg[k]), decision(gt[k]), frames[k[0]]) for k in keys]
        ok = [a is not None and a == b for a, b, _ in pairs]
        part = [sum(a is not None and b is not None and a[i] == b[i] for a, b, _ in pairs) for i in range(3)]
        same = [o for o, (_, _, f) in zip(ok, pairs, strict=True) if f]
        n = len(pairs)
        print(f"| {label} | {n} | {sum(ok) / max(1, n):.2f} ({sum(ok)}/{n}) | {part[0]}/{n} | {part[1]}/{n} | "
              f"{part[2]}/{n} | {sum(same) / max(1, len(same)):.2f} ({sum(same)}/{len(same)}) |")
    return 0


#: K_rel that keeps every relation (as ``--perception gt`` does).
ALL_RELATIONS = 10**6


def agreement(rows: list[dict[str, Any]]) -> tuple[int, int, list[int]]:
    """Of replanned decisions: how many equal the gt campaign's, how many there are, and how many
    agree in task, target and cooperation each."""
    ok = sum(r["decision"] is not None and r["decision"] == r["gt_decision"] for r in rows)
    part = [sum(r["decision"] is not None and r["gt_decision"] is not None
                and r["decision"][i] == r["gt_decision"][i] for r in rows) for i in range(3)]
    return ok, len(rows), part


def replan(data: Path, gt_run: Path, sources: list[str], tau_det: float, k_rel: int, out: Path | None,
           transform: Any = None, quiet: bool = False) -> dict[tuple[str, str, str], dict[str, Any]]:
    """Decisions from each relation source on the collected frames, against the gt campaign's.

    Per frame (identical to the campaign's, ``collect``), the model's logged raw SGDet output is given
    each source's relations, admitted (Eqs. 15, 20: the campaign's tau_det and K_rel), placed in the
    simulation from the depth image as a campaign trial does (``agrilogic/sim/perceived.py``) and
    planned with every planner of the gt campaign, with that record's seed and motion gate
    (``agrilogic/eval/replay/replanner.py``): a campaign ``--perception sgg --relations X`` without
    the render and the network. Prints the decision agreement (task, target, cooperation) per source
    and planner; ``--out`` keeps every decision as JSON lines (resumable). ``transform(pred, gt, view)``,
    where given, replaces each frame's raw prediction before the source is applied (the oracle
    variants of ``benchmarks/sgg_ceiling.py``). Returns every decision by (pair, source, planner)."""
    from agrilogic.eval.records.log import truth_ids, truth_target
    from agrilogic.eval.replay.replanner import Replanner
    from agrilogic.facts import build_facts
    from agrilogic.gates import AdmissionConfig, admit
    from agrilogic.ontology import Ontology
    from agrilogic.scene import scene_from_json
    from agrilogic.sim.perceived import ground_perceived
    from perception.graph import default_vocab, scene_json
    from perception.relations.source import apply_source

    gt = {}
    for line in (gt_run / "trials.jsonl").read_text(encoding="utf-8").splitlines():
        if line.strip():
            rec = json.loads(line)
            gt[(rec["config"]["pair"], rec["config"].get("label", rec["config"]["planner"]))] = rec
    labels = sorted({k[1] for k in gt})
    done: dict[tuple[str, str, str], dict[str, Any]] = {}
    if out is not None and out.is_file():
        for line in out.read_text(encoding="utf-8").splitlines():
            if line.strip():
                row = json.loads(line)
                done[(row["pair"], row["source"], row["planner"])] = row
    onto, vocab = Ontology.load(), default_vocab()
    gates = AdmissionConfig(tau_det, k_rel)

    def decision(plan: dict[str, Any] | None, truth: dict[str, str] | None) -> list[Any] | None:
        if plan is None:
            return None
        return [str(plan["task"]), truth_target(plan.get("target_id"), truth), bool(plan["cooperation"])]

    replanners = {k: Replanner(rec) for k, rec in gt.items()}
    for pair, gt_raw, gt_graph, (pred, view) in _load(data):
        if transform is not None:
            pred = transform(pred, gt_graph, view)
        for source in sources:
            if all((pair, source, label) in done for label in labels):
                continue
            p2 = apply_source(pred, source, view, tau_det)
            raw = scene_json(p2, vocab, image=f"{pair}/rgb.png")
            raw["width"], raw["height"] = view.shape[1], view.shape[0]
            scene = admit(scene_from_json(raw, pair, onto), gates, onto.relations).scene.to_json()
            scene = ground_perceived(scene, gt_raw, view.depth_m, by_id=False)
            truth = truth_ids({"scene": {"predicted": scene}})
            facts = build_facts(scene_from_json(dict(scene), str(scene.get("scene_id", pair))), gates)
            for label in labels:
                rec = gt.get((pair, label))
                if rec is None:
                    continue
                row = {"pair": pair, "source": source, "planner": label,
                       "decision": decision(replanners[(pair, label)].plan(facts, scene), truth),
                       "gt_decision": decision(rec.get("plan"), None)}
                done[(pair, source, label)] = row
                if out is not None:
                    with out.open("a", encoding="utf-8") as f:
                        f.write(json.dumps(row) + "\n")
        if not quiet:
            print(f"{pair}: done", flush=True)
    if quiet:
        return done
    print(f"{len({k[0] for k in done})} frames; decision agreement with the gt campaign's decisions "
          f"(tau_det {tau_det:g}, K_rel {k_rel})")
    print("| relations | planner | decision | task | target | cooperation |\n|---|---|---:|---:|---:|---:|")
    for source in sources:
        for label in labels:
            ok, n, part = agreement([r for k, r in sorted(done.items()) if k[1] == source and k[2] == label])
            print(f"| {source} | {label} | {ok / max(1, n):.2f} ({ok}/{n}) | {part[0]}/{n} | {part[1]}/{n} | "
                  f"{part[2]}/{n} |")
    return done


def main(argv: list[str] | None = None) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("replan")
    p.add_argument("data", type=Path)
    p.add_argument("gt_run", type=Path)
    p.add_argument("--sources", default="learned,geometric,fused")
    p.add_argument("--tau-det", type=float, default=0.5)
    p.add_argument("--k-rel", type=int, default=100)
    p.add_argument("--out", type=Path, default=None)
    p = sub.add_parser("agree")
    p.add_argument("sgg_run", type=Path)
    p.add_argument("gt_run", type=Path)
    args = ap.parse_args(argv)
    if args.cmd == "replan":
        replan(args.data, args.gt_run, args.sources.split(","), args.tau_det, args.k_rel, args.out)
        return 0
    return agree(args.sgg_run, args.gt_run)


if __name__ == "__main__":
    sys.exit(main())
