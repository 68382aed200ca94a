"""What-if for issue #27 (lever 4): thin by metric fruit size instead of visible box area.

The rule sheet (asp/reference.lp) and both planners thin the fruit with the smallest *visible* box
of the largest dense cluster (Algorithm 1's SELECT THIN TARGETS). The smallest visible box is
usually the most hidden fruit, which is the fruit the detector misses. This script asks what the
decision agreement on thinning scenes would be if both planners thinned the smallest *fruit*
instead, the ground truth with each fruit's true diameter and perception with a diameter
estimated from its box and the depth image (the longer box side x depth / f_x, Eq. 24).

Nothing in asp/ changes: for each scene the packaged planner files are loaded with their box-area
thinning key replaced by ``thin_size_um/2`` and the scene's diameters appended as facts
(``--replace-rules planner.lp=... baseline.lp=...``; a checked text substitution: the script stops
if the packaged line is not there). The unmodified rules give the "area" rows on the same scenes.

    MUJOCO_GL=egl python benchmarks/sgg_thin_size_whatif.py --seeds 1000:1040 --out runs/r27/thin-size.jsonl
    MUJOCO_GL=egl python benchmarks/sgg_thin_size_whatif.py --seeds 1000:1040 --k-rel 1000000   # every relation

Scenes: ``sim scene``'s dense_unripe and dense_unripe_occluded presets at 640x360 (the first
variant whose labels match the scenario, as ``sim scene`` draws it), kept when the rule sheet's
task is thin. Perception: the shipped model, the shipped relation source, τ_det and K_rel as a
``campaign --perception sgg`` trial has them (``--k-rel`` sets the budget); ground truth with every relation (as
``--perception gt``). Decisions only: no motion gate. Prints one JSON line per scene and a summary.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
from functools import lru_cache
from pathlib import Path
from typing import Any

SCENARIOS = ("dense_unripe", "dense_unripe_occluded")
# the packaged lines whose box-area key becomes the size key (asp/planner.lp, asp/baseline.lp)
SUBSTITUTIONS = {
    "planner.lp": ("#minimize { A@43 : cand_task(thin), cand_target(I), in_dense(I), area(I, A) }.",
                   "#minimize { A@43 : cand_task(thin), cand_target(I), in_dense(I), thin_size_um(I, A) }."),
    "baseline.lp": ("key(I, A, 0, 0) :- alg_task(thin), thin_cluster(R), cluster_of(I, R), area(I, A).",
                    "key(I, A, 0, 0) :- alg_task(thin), thin_cluster(R), cluster_of(I, R), thin_size_um(I, A)."),
}


def variant_files(folder: Path, sizes: dict[int, int]) -> list[str]:
    """The packaged planner files with the size key and ``sizes`` as ``thin_size_um/2`` facts (the
    rules planner's program takes no added files, so the facts go into each replaced file), written
    under ``folder``; ``NAME=FILE`` items for ``--replace-rules``."""
    from agrilogic.solver.ruleset import packaged_dir

    facts = "".join(f"thin_size_um({i},{d}).\n" for i, d in sorted(sizes.items()))
    out = []
    for name, (old, new) in SUBSTITUTIONS.items():
        text = (packaged_dir() / name).read_text(encoding="utf-8")
        if text.count(old) != 1:
            sys.exit(f"sgg_thin_size_whatif: asp/{name} no longer holds the thinning key this script replaces")
        path = folder / name.replace(".lp", "_size.lp")
        # first, in the base part (planner.lp ends with a #program part of its own)
        path.write_text("% the what-if's per-object diameters\n" + facts + text.replace(old, new), encoding="utf-8")
        out.append(f"{name}={path}")
    return out


def estimated_diameter_um(obj: dict[str, Any], fx_px: float) -> int:
    """The longer box side at the object's depth (Eq. 24), micrometres."""
    x1, y1, x2, y2 = (float(v) for v in obj["bbox"])
    return round(max(x2 - x1, y2 - y1) * float(obj["depth"]) / fx_px * 1e6)


@lru_cache(maxsize=1)
def packaged_rules() -> Any:
    """The packaged rules as they are, loaded once (the "area" runs of every scene share them)."""
    from agrilogic.solver.ruleset import RuleSet

    return RuleSet.load()


def decide(scene: dict[str, Any], k_rel: int, tau_det: float, sizes: dict[int, int] | None,
           folder: Path) -> dict[str, tuple[str, int | None, bool]]:
    """Each planner's (task, target, cooperation) on ``scene``; with ``sizes``: the size-key variant."""
    from agrilogic.facts import build_facts
    from agrilogic.gates import AdmissionConfig
    from agrilogic.planners.asp import AspPlanner
    from agrilogic.planners.rules import RulePlanner
    from agrilogic.scene import scene_from_json
    from agrilogic.solver.ruleset import RuleSet

    facts = build_facts(scene_from_json(scene, "whatif"), AdmissionConfig(tau_det, k_rel))
    rules = packaged_rules() if sizes is None else RuleSet.load(replace=variant_files(folder, sizes))
    out = {}
    for name, planner in (("rules", RulePlanner(rules)), ("asp", AspPlanner(rules))):
        plan = planner.plan(facts).plan
        out[name] = ("none", None, False) if plan is None else (plan.task, plan.target_id, plan.cooperation)
    return out


def seed_range(text: str) -> tuple[int, int] | None:
    """``FROM:TO`` as two integers, or None when it is not one."""
    parts = text.split(":")
    if len(parts) != 2 or not all(p.strip().isdigit() for p in parts):
        return None
    lo, hi = int(parts[0]), int(parts[1])
    return (lo, hi) if lo < hi else None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", default="1000:1030", help="FROM:TO, the sim seeds (TO excluded)")
    ap.add_argument("--k-rel", type=int, default=None, metavar="K",
                    help="the perceived graph's relation budget (default: the campaign's, 100)")
    ap.add_argument("--out", type=Path, default=None, help="also write the per-scene lines here")
    args = ap.parse_args(argv)
    seeds = seed_range(args.seeds)
    if seeds is None:
        print(f"sgg_thin_size_whatif: --seeds must be FROM:TO with 0 <= FROM < TO, got {args.seeds!r}", file=sys.stderr)
        return 2
    if args.k_rel is not None and args.k_rel < 0:
        print(f"sgg_thin_size_whatif: --k-rel must be >= 0, got {args.k_rel}", file=sys.stderr)
        return 2
    lo, hi = seeds
    os.environ.setdefault("MUJOCO_GL", "egl")
    from agrilogic.eval.trial.observe_view import perceive_view
    from agrilogic.eval.trial.spec import GT_K_REL, TrialConfig
    from agrilogic.sim.bundle import generate_scene
    from perception.shipped import model_tau_det, resolve_model

    model = resolve_model(None)
    cfg = TrialConfig(perception="sgg", relations="fused", tau_det=model_tau_det(model),  # the campaign's default
                      width=640, height=360, k_rel=args.k_rel)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for seed in range(lo, hi):
            for scenario in SCENARIOS:
                sim = generate_scene(seed, scenario, 640, 360)
                try:
                    if sim.labels["task"] != "thin":
                        continue
                    gt = json.loads(json.dumps(sim.graph))
                    fx = float(gt["camera"]["fx"])
                    true_um = {int(o["id"]): round(2e6 * float(sim.canopy.part(int(o["sim_part"])).geoms[0].size[0]))
                               for o in gt["objects"] if o["class"] == "fruit"}
                    seen = json.loads(json.dumps(perceive_view(cfg, seed, sim.obs, sim.graph).graph))
                finally:
                    sim.close()
                gt_of = {int(o["id"]): o.get("gt_id") for o in seen["objects"]}
                est_um = {int(o["id"]): estimated_diameter_um(o, fx) for o in seen["objects"] if o["class"] == "fruit"}
                gt_est_um = {i: estimated_diameter_um(o, fx) for o in gt["objects"]
                             if o["class"] == "fruit" for i in [int(o["id"])]}
                runs = {
                    "area": (decide(gt, GT_K_REL, 0.0, None, folder),
                             decide(seen, cfg.effective_k_rel, cfg.tau_det, None, folder)),
                    "size": (decide(gt, GT_K_REL, 0.0, true_um, folder),
                             decide(seen, cfg.effective_k_rel, cfg.tau_det, est_um, folder)),
                    "size-estimated": (decide(gt, GT_K_REL, 0.0, gt_est_um, folder),
                                       decide(seen, cfg.effective_k_rel, cfg.tau_det, est_um, folder)),
                }
                row: dict[str, Any] = {"seed": seed, "scenario": scenario,
                                       "detected": sorted({int(g) for g in gt_of.values() if g is not None})}
                for key, (truth, perceived) in runs.items():
                    for planner in ("rules", "asp"):
                        t, p = truth[planner], perceived[planner]
                        p_mapped = (p[0], None if p[1] is None else gt_of.get(p[1]), p[2])
                        row[f"{key}/{planner}"] = {"gt": list(t), "sgg": list(p_mapped), "agree": tuple(t) == p_mapped}
                matched = [(est_um[i], true_um[g]) for i, g in gt_of.items() if i in est_um and g in true_um]
                row["diameter_error"] = [round(e / t - 1.0, 3) for e, t in matched]
                print(json.dumps(row), flush=True)
                rows.append(row)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text("".join(json.dumps(r) + "\n" for r in rows), encoding="utf-8")
    print(f"{len(rows)} thinning scenes (seeds {lo}..{hi - 1}, K_rel {cfg.effective_k_rel}); "
          "decision agreement (task, target, cooperation):")
    for key in ("area", "size", "size-estimated"):
        cells = [f"{planner} {sum(r[f'{key}/{planner}']['agree'] for r in rows)}/{len(rows)}"
                 for planner in ("rules", "asp")]
        print(f"  {key:15s} " + ", ".join(cells))
    for key in ("area", "size"):
        for planner in ("rules", "asp"):
            picks = [r[f"{key}/{planner}"] for r in rows]
            other = [c for c in picks if not c["agree"] and c["gt"][0] == c["sgg"][0] and c["gt"][1] != c["sgg"][1]]
            found = sum(c["gt"][1] in r["detected"] for r, c in zip(rows, picks, strict=True) if c in other)
            print(f"  {key}/{planner}: another target in {len(other)} (the truth's target detected in {found})")
    errs = sorted(abs(e) for r in rows for e in r["diameter_error"])
    if errs:
        print(f"  estimated diameter of the matched fruits: median |error| {errs[len(errs) // 2]:.3f}, "
              f"90th percentile {errs[int(len(errs) * 0.9)]:.3f} ({len(errs)} fruits)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
