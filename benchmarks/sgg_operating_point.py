"""Choose a scene-graph model's operating point (the admission gate's tau_det) on validation trials.

Usage: python benchmarks/sgg_operating_point.py GT_RUN SGG_RUN [SGG_RUN ...] [--write MODEL_DIR]

GT_RUN is a campaign with ``--perception gt``; each SGG_RUN the same campaign (same seed, mix,
size and planners) with ``--perception sgg:MODEL --tau-det S``, one S per run (read from its
``campaign.json``). Run them on a campaign seed other than the test trials' (the results page
and BENCHMARKS.md use seed 0; docs/perception.md, "The operating point", uses seed 1). For each
tau_det it prints the decision agreement (task, target, cooperation planned on the model's graph
against the ground truth's, ``sgg_decisions.py``) per planner, and picks the tau_det with the
highest mean over the planners (ties: the lower tau_det). ``--write`` records the choice as
``operating_point`` in the model's ``config.json`` (``perception.shipped.operating_tau_det``),
which ``campaign --perception sgg`` and ``sgg predict`` then use when no ``--tau-det`` is given.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from sgg_decisions import _records, agreement


def _tau_det(run: Path) -> float:
    return float(json.loads((run / "campaign.json").read_text(encoding="utf-8"))["trial"]["tau_det"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("gt", help="the --perception gt campaign")
    ap.add_argument("sgg", nargs="+", help="the --perception sgg campaigns, one per tau_det")
    ap.add_argument("--write", metavar="MODEL_DIR", help="record the chosen tau_det in this model's config.json")
    args = ap.parse_args(argv)
    gt = _records(Path(args.gt))
    table = []
    for run in map(Path, args.sgg):
        per = agreement(_records(run), gt)
        table.append((_tau_det(run), per, sum(ok / n for ok, n in per.values()) / len(per)))
    table.sort(key=lambda row: row[0])
    labels = sorted({label for _, per, _ in table for label in per})
    print("| tau_det | " + " | ".join(labels) + " | mean |")
    print("|---:|" + "---:|" * (len(labels) + 1))
    for tau, per, mean in table:
        cells = " | ".join(f"{per[lb][0] / per[lb][1]:.2f} ({per[lb][0]}/{per[lb][1]})" for lb in labels)
        print(f"| {tau:g} | {cells} | {mean:.2f} |")
    best = max(table, key=lambda row: (row[2], -row[0]))
    print(f"\nchosen: tau_det = {best[0]:g} (mean decision agreement {best[2]:.2f})")
    if args.write:
        config = Path(args.write) / "config.json"
        meta = json.loads(config.read_text(encoding="utf-8"))
        seeds = sorted({json.loads((Path(r) / "campaign.json").read_text(encoding="utf-8"))["seed"] for r in args.sgg})
        meta["operating_point"] = {
            "tau_det": best[0],
            "chosen_on": f"campaign seed {', '.join(map(str, seeds))} (validation trials, not the test trials "
                         f"of seed 0): the highest mean decision agreement with the ground truth's decisions "
                         f"over {', '.join(labels)}, among tau_det {', '.join(f'{t:g}' for t, _, _ in table)}",
            "agreement": {f"{t:g}": {lb: round(per[lb][0] / per[lb][1], 3) for lb in labels} for t, per, _ in table},
        }
        config.write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
        print(f"wrote operating_point to {config}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
