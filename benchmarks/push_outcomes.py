"""Per-push outcomes of campaigns, single shot against closed loop (docs/sim.md "The closed loop").

Reads the ``execution.pushes`` and ``execution.loop`` fields of each campaign's trials.jsonl
(agrilogic/sim/push_loop.py) and prints Markdown tables:

1. per campaign: trials, reference-cooperative trials, their successes, trials with a push, pushes
   and looks per cooperative trial, revisions, extra simulated time, how the loops ended, safety risks;
2. per push, by direction family (the gate's candidate name without ``_long``/``_sweep``):
   touched the occluder, occluder displacement and Δ visible fraction (median [quartiles]),
   access clear after;
3. the gate's predicted clearance (motion/clearing.py) against the measured Δ visible fraction:
   mean error, mean absolute error and Pearson r per family, and the same errors of the calibrated
   prediction (``calibrated_clearance``, what ``--push-direction ranked`` ranks by);
4. ``--per-trial``: every reference-cooperative trial of the first two campaigns side by side.

A trial run with ``--at-max-pushes approach`` whose primary arm approached without a clear look
(``execution.loop.approached_uncleared``) is marked ``U``; the "coop. success, stop at max" column
counts the cooperative successes without those (what ``--at-max-pushes stop`` would have scored: the
same trial up to the last push, then no approach).

Usage: python benchmarks/push_outcomes.py RUN_DIR [RUN_DIR ...] [--per-trial]
"""

from __future__ import annotations

import collections
import json
import statistics
import sys
from pathlib import Path
from typing import Any

from motion.clearing import calibrated_clearance


def _records(run: Path) -> list[dict[str, Any]]:
    return [json.loads(line) for line in (run / "trials.jsonl").open(encoding="utf-8") if line.strip()]


def _family(name: str | None) -> str:
    base = (name or "none").replace("_long", "").replace("_sweep", "")
    return base


def _q(xs: list[float]) -> str:
    if not xs:
        return "–"
    if len(xs) < 4:
        return f"{statistics.median(xs):+.3f}"
    q1, q2, q3 = statistics.quantiles(xs, n=4)
    return f"{q2:+.3f} [{q1:+.3f}, {q3:+.3f}]"


def _coop(r: dict[str, Any]) -> bool:
    return bool(r["reference"]["cooperation"])


def campaign_row(run: Path, recs: list[dict[str, Any]]) -> str:
    coop = [r for r in recs if _coop(r)]
    ex = [r["execution"] for r in coop]
    pushed = [e for e in ex if e.get("pushes")]
    loops = [e.get("loop") or {} for e in ex]
    ends = collections.Counter(str(lp.get("end", "–")) for lp, e in zip(loops, ex, strict=True) if e.get("pushes"))
    n_push = sum(len(e.get("pushes") or []) for e in ex)
    looks = sum(int(lp.get("observations", 0)) for lp in loops)
    revs = sum(len(lp.get("revisions") or []) for lp in loops)
    extra = [float(lp.get("extra_time_s", 0.0)) for lp in loops if lp]
    protocol = next((str(lp["protocol"]) for lp in loops if lp.get("protocol")), "single")
    ok = sum(bool(e.get("success")) for e in ex)
    ok_stop = sum(bool(e.get("success")) and not (e.get("loop") or {}).get("approached_uncleared") for e in ex)
    ok_all = sum(bool(r["execution"].get("success")) for r in recs)
    safe_all = sum(r["execution"].get("outcome") == "success_safe" for r in recs)
    risk = sum(r["execution"].get("outcome") == "success_with_safety_risk" for r in recs)
    non = [r for r in recs if not _coop(r)]
    non_ok = sum(bool(r["execution"].get("success")) for r in non)
    mean_extra = statistics.mean(extra) if extra else 0.0
    return (f"| `{run.name}` | {protocol} | {len(recs)} | {ok_all} ({safe_all} safe, {risk} risk) | "
            f"{non_ok} / {len(non)} | **{ok} / {len(coop)}** | {ok_stop} / {len(coop)} | {len(pushed)} | "
            f"{n_push / max(1, len(coop)):.2f} | {looks / max(1, len(coop)):.2f} | {revs} | {mean_extra:.2f} | "
            f"{', '.join(f'{k} {v}' for k, v in sorted(ends.items())) or '–'} |")


def _pearson(xs: list[float], ys: list[float]) -> float | None:
    if len(xs) < 3 or statistics.pstdev(xs) == 0 or statistics.pstdev(ys) == 0:
        return None
    return statistics.correlation(xs, ys)


def push_tables(runs: list[tuple[Path, list[dict[str, Any]]]]) -> list[str]:
    out = ["| campaign | direction | pushes | touched | displacement [m] median | Δ visible fraction "
           "median [q1, q3] | access clear after |", "|---|---|---|---|---|---|---|"]
    cal = ["| campaign | direction | pushes with a prediction | predicted clearance mean | measured Δ mean | "
           "mean error (pred − meas) | mean abs. error | Pearson r | calibrated mean | calibrated: mean error | "
           "calibrated: mean abs. error |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for run, recs in runs:
        fam: dict[str, list[dict[str, Any]]] = collections.defaultdict(list)
        for r in recs:
            for p in r["execution"].get("pushes") or []:
                fam[_family(p.get("direction"))].append(p)
                fam["all"].append(p)
        for name in sorted(fam, key=lambda k: (k == "all", k)):
            ps = fam[name]
            dv = [p["visible_fraction_after"] - p["visible_fraction_before"] for p in ps
                  if p.get("visible_fraction_after") is not None and p.get("visible_fraction_before") is not None]
            disp = [p["occluder_displacement_m"] for p in ps if p.get("occluder_displacement_m") is not None]
            touched = sum(bool(p.get("contact_occluder")) for p in ps)
            clear = sum(bool(p.get("clear_after")) for p in ps)
            out.append(f"| `{run.name}` | {name} | {len(ps)} | {touched} | "
                       f"{statistics.median(disp) if disp else float('nan'):.3f} | {_q(dv)} | {clear} |")
            kept = [p for p in ps if p.get("predicted_clearance") is not None
                    and p.get("visible_fraction_after") is not None and p.get("visible_fraction_before") is not None]
            pairs = [(float(p["predicted_clearance"]), p["visible_fraction_after"] - p["visible_fraction_before"])
                     for p in kept]
            cals = [calibrated_clearance(str(p["direction"]), float(p["predicted_clearance"])) for p in kept]
            if pairs:
                pr, me = [a for a, _ in pairs], [b for _, b in pairs]
                err = [a - b for a, b in pairs]
                cerr = [c - b for c, b in zip(cals, me, strict=True)]
                r_ = _pearson(pr, me)
                cal.append(f"| `{run.name}` | {name} | {len(pairs)} | {statistics.mean(pr):.3f} | "
                           f"{statistics.mean(me):+.3f} | {statistics.mean(err):+.3f} | "
                           f"{statistics.mean(abs(e) for e in err):.3f} | {'–' if r_ is None else f'{r_:+.2f}'} | "
                           f"{statistics.mean(cals):.3f} | {statistics.mean(cerr):+.3f} | "
                           f"{statistics.mean(abs(e) for e in cerr):.3f} |")
    return [*out, "", *cal]


def per_trial(a: list[dict[str, Any]], b: list[dict[str, Any]]) -> list[str]:
    by_b = {r["trial_id"]: r for r in b}
    out = ["| trial | scenario | A: outcome (pushes: direction Δvf touched clear) | B: outcome | B: loop end |",
           "|---|---|---|---|---|"]
    for r in a:
        if not _coop(r):
            continue
        o = by_b.get(r["trial_id"])

        def desc(x: dict[str, Any] | None) -> str:
            if x is None:
                return "–"
            e = x["execution"]
            ps = "; ".join(f"{p.get('direction')} {p['visible_fraction_after'] - p['visible_fraction_before']:+.2f} "
                           f"{'T' if p.get('contact_occluder') else '-'}{'C' if p.get('clear_after') else 'B'}"
                           for p in e.get("pushes") or [] if p.get("visible_fraction_after") is not None)
            u = " U" if (e.get("loop") or {}).get("approached_uncleared") else ""
            return f"{e.get('outcome') or e.get('abort_reason')}{u} ({ps or 'no push'})"
        end = ((o or {}).get("execution", {}).get("loop") or {}).get("end", "–")
        out.append(f"| {r['trial_id']} | {r['config']['scenario']} | {desc(r)} | {desc(o)} | {end} |")
    return out


def main(argv: list[str]) -> None:
    runs = [Path(a) for a in argv if not a.startswith("--")]
    loaded = [(run, _records(run)) for run in runs]
    print("| campaign | protocol | N | success | non-coop. success | **coop. success** | coop. success, stop at max "
          "| coop. with a push | pushes / coop. trial | looks / coop. trial | revisions | extra time / trial [s] "
          "| loop ends |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for run, recs in loaded:
        print(campaign_row(run, recs))
    print()
    print("\n".join(push_tables(loaded)))
    if "--per-trial" in argv and len(loaded) >= 2:
        print()
        print("\n".join(per_trial(loaded[0][1], loaded[1][1])))


if __name__ == "__main__":
    main(sys.argv[1:])
