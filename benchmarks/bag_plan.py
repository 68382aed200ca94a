"""Benchmark: ``agrilogic bag plan`` throughput on 640x360 RGB-D frames, with and without ``--feasibility``.

The recording: ``--scenes`` simulated scenes (``agrilogic sim scene --width 640 --height 360``,
seeds 1, 2, ...) written as ``--frames`` colour / depth (``16UC1``) / camera-info triples at 30 Hz
(scene k % scenes for frame k) with ``/tf_static``, through agrilogic/ros/sim_bag.py's own
message builders. Each configuration runs ``agrilogic bag plan`` once as a child process and
reports the wall time of the whole command (model load, scan, planning, writing OUT) and the
steady rate ``bag plan`` prints itself (frames / seconds since the first frame started, i.e.
without the model load), the CPU time the command used (user + system, all its threads: on a
shared machine the wall time says more about the other jobs than about ``bag plan``), and the
mean per-frame perception / planning / motion wall time from OUT/frames.jsonl.

Run:  nice -n 10 .venv/bin/python benchmarks/bag_plan.py [--frames 20] [--scenes 3] [--threads N] [--work DIR]
          [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import cpu_name  # noqa: E402

W, H = 640, 360
RATE = re.compile(r"\(([0-9.]+) frames/s\)")


def _agrilogic(*argv: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    return subprocess.run([sys.executable, "-m", "agrilogic", *argv], capture_output=True, text=True, env=env,
                          check=False)


def make_recording(work: Path, frames: int, scenes: int) -> Path:
    """The benchmark recording (module docstring), reused when already in ``work``."""
    import numpy as np

    from agrilogic.ros.sim_bag import START_NS, camera_items, static_items
    from agrilogic.ros.writer import write_recording
    from agrilogic.sim.bundle import read_bundle

    bag = work / f"bench-{W}x{H}-{frames}f-{scenes}s"
    if bag.exists():
        return bag
    bundles = []
    for seed in range(1, scenes + 1):
        out = work / f"scene{seed}"
        if not out.exists():
            done = _agrilogic("sim", "scene", "--seed", str(seed), "--scenario", "ripe_leaf_occluded",
                              "--out", str(out), "--width", str(W), "--height", str(H))
            if done.returncode != 0:
                raise SystemExit(f"sim scene failed: {done.stderr.strip()}")
        bundles.append(read_bundle(out))
    items = []
    for k in range(frames):
        b = bundles[k % scenes]
        stamp = START_NS + round(k * 1e9 / 30)
        items += camera_items(stamp, np.asarray(b.rgb), np.asarray(b.depth_m), b.scene["camera"])
    items += static_items(bundles[0].scene["camera"], None)
    return write_recording(bag, items)


def run(bag: Path, work: Path, extra: list[str]) -> dict[str, Any]:
    out = work / f"out-{'-'.join(x.strip('-') for x in extra) or 'plain'}-{time.time_ns()}"
    t0 = time.perf_counter()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    done = _agrilogic("bag", "plan", str(bag), "--out", str(out), *extra)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if done.returncode != 0:
        raise SystemExit(f"bag plan {' '.join(extra)} failed ({done.returncode}): {done.stderr.strip()[-400:]}")
    rates = RATE.findall(done.stderr)
    lines = [json.loads(x) for x in (out / "frames.jsonl").read_text(encoding="utf-8").splitlines()]
    mean = {k: round(sum(x["timing_ms"][k] for x in lines) / len(lines), 1) for k in ("perception", "planning",
                                                                                    "motion")}
    return {"options": " ".join(extra) or "(none)", "frames": len(lines), "wall_s": round(wall, 2),
            "cpu_s": round(cpu, 2),
            "end_to_end_frames_per_s": round(len(lines) / wall, 3),
            "steady_frames_per_s": float(rates[-1]) if rates else None, "mean_ms": mean,
            "accepted": sum(1 for x in lines if x["accepted"]),
            "feasible": sum(1 for x in lines if x["feasible"])}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--frames", type=int, default=20)
    p.add_argument("--scenes", type=int, default=3)
    p.add_argument("--work", type=Path, default=None, help="keep the recording and outputs here")
    p.add_argument("--threads", type=int, default=None, help="bag plan --threads N (torch threads)")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    work = args.work or Path(tempfile.mkdtemp(prefix="bag-plan-bench-"))
    work.mkdir(parents=True, exist_ok=True)
    bag = make_recording(work, args.frames, args.scenes)
    start = os.getloadavg()[0]
    threads = [] if args.threads is None else ["--threads", str(args.threads)]
    rows = [run(bag, work, threads), run(bag, work, [*threads, "--feasibility"])]
    load = os.getloadavg()
    head = (f"bag plan on {args.frames} frames of {W}x{H} ({args.scenes} scenes), {os.cpu_count()} CPUs "
            f"({cpu_name()}), load average "
            f"{start:.2f} before, {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} after the runs")
    if args.json:
        print(json.dumps({"header": head, "rows": rows}, indent=1))
        return 0
    print(head)
    print("| options | frames | wall [s] | CPU [s] | end to end [frames/s] | steady [frames/s] | perception [ms] | "
          "planning [ms] | motion [ms] | accepted | feasible |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        m = r["mean_ms"]
        print(f"| {r['options']} | {r['frames']} | {r['wall_s']} | {r['cpu_s']} | {r['end_to_end_frames_per_s']} | "
              f"{r['steady_frames_per_s']} | {m['perception']} | {m['planning']} | {m['motion']} | "
              f"{r['accepted']} | {r['feasible']} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
