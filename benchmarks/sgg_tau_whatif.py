"""What-if for issue #12: does the detection threshold τ_det limit the decisions from pixels?

Under ``--perception sgg`` the planner on the model's graph often prunes where it thins on the
ground truth: the model's low-score leaf detections (fragments of one leaf, leaves at the image
edge) reach Algorithm 1's δ_leaf = 3 (asp/agronomy.lp). The FACTs admit every detection with
s_i ≥ τ_det = 0.05 (the paper's Table 1). This script re-plans every record of an sgg campaign,
with the record's own planner, seed and gate (agrilogic/eval/replay/replanner.py), on the FACTs
of its logged predicted graph admitted at each τ_det given. The logged graph already holds only
the top K_rel relations admitted at the campaign's τ_det, so a higher τ_det here drops objects
and their relations but admits no relation the campaign left out (an approximation).

Prints decision / task / target / cooperation agreement with the reference per planner and
τ_det, and the decision agreement per reference task.

Usage: MUJOCO_GL=egl python benchmarks/sgg_tau_whatif.py RUN_DIR/trials.jsonl [--tau 0.05,0.2,0.4]
       [--planner rules,asp]
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from whatif_table import Rows, print_agreement

from agrilogic.eval.records.log import truth_ids
from agrilogic.eval.replay.replanner import Replanner, agrees, decision_of
from agrilogic.facts import build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.scene import scene_from_json


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("trials", help="an sgg campaign's trials.jsonl")
    ap.add_argument("--tau", default="0.05,0.2,0.4", help="τ_det values, comma-separated")
    ap.add_argument("--planner", default=None, help="only these planner labels (comma-separated)")
    args = ap.parse_args(argv)
    taus = [float(t) for t in args.tau.split(",")]
    labels = set(args.planner.split(",")) if args.planner else None
    with open(args.trials, encoding="utf-8") as f:
        records = [json.loads(line) for line in f if line.strip()]
    rows: Rows = {}
    for rec in records:
        label = rec["config"]["label"]
        if labels is not None and label not in labels:
            continue
        pred: dict[str, Any] = rec["scene"]["predicted"]
        rp, ref, truth = Replanner(rec), rec["reference"], truth_ids(rec)
        scene = scene_from_json(dict(pred), str(pred.get("scene_id", "scene")))
        for tau in taus:
            facts = build_facts(scene, AdmissionConfig(tau, rp.cfg.effective_k_rel))
            got = agrees(decision_of(rp.plan(facts, pred)), ref, truth)
            rows.setdefault((label, f"{tau:g}"), []).append((str(ref["task"]), got))
    print_agreement(rows, "τ_det")
    return 0


if __name__ == "__main__":
    sys.exit(main())
