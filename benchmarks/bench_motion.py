"""Benchmark of the motion layer (a script, not a test).

Measures, on the embedded model and (when ../shared is present) the RB-Y1 URDF:
IK per goal, one collision check per configuration, OMPL RRTConnect planning time, and
whole-plan feasibility on the example scenes. Prints a Markdown section.

    python benchmarks/bench_motion.py [--repeat 30] [--robot PATH]
"""

from __future__ import annotations

import argparse
import functools
import json
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from agrilogic.plan import Plan  # noqa: E402
from agrilogic.scene import scene_from_json  # noqa: E402
from motion.collision import CollisionWorld, Obstacle, obstacles_from_scene  # noqa: E402
from motion.embedded import embedded_urdf  # noqa: E402
from motion.feasibility import FeasibilityGate  # noqa: E402
from motion.gate_config import MotionGateConfig  # noqa: E402
from motion.ik import IKConfig, build_ik, solve_ik  # noqa: E402
from motion.planning import PlanningConfig, plan_joint_path  # noqa: E402
from motion.primitives import Pose  # noqa: E402
from motion.robot import RobotModel, build_robot  # noqa: E402

EXAMPLES = ("reach_occluded_fruit", "reach_unreachable", "reach_stem_blocked")
RBY1 = ROOT.parent / "shared" / "robots" / "rby1a" / "model.urdf"


def timed(fn: Callable[[], object], repeat: int) -> list[float]:
    """Wall times [ms] of ``repeat`` calls after one warm-up call."""
    fn()
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append((time.perf_counter() - t0) * 1e3)
    return out


def stats(values: list[float]) -> str:
    v = sorted(values)
    p90 = v[min(len(v) - 1, int(0.9 * len(v)))]
    return f"{statistics.median(v):.3f} | {p90:.3f} | {len(v)}"


def ik_goals(robot: RobotModel, n: int) -> list[tuple[str, Pose]]:
    """Reachable goals: FK of seeded configurations near the home pose."""
    import pinocchio as pin

    rng = np.random.default_rng(0)
    data = robot.model.createData()
    lo, hi = np.asarray(robot.lower_rad), np.asarray(robot.upper_rad)
    goals = []
    for k in range(n):
        side = ("right", "left")[k % 2]
        sl = robot.arm(side).q_slice
        q = np.array(robot.q_home)
        q[sl] = np.clip(q[sl] + rng.uniform(-0.7, 0.7, 7), lo[sl], hi[sl])
        pin.framesForwardKinematics(robot.model, data, q)
        m = data.oMf[robot.arm(side).tcp_frame]
        goals.append((side, Pose(m.rotation, m.translation)))
    return goals


def bench_model(robot: RobotModel, repeat: int) -> list[tuple[str, str]]:
    rows = []
    # IK per goal (Eq. 29): one solve each, from the home pose.
    times = []
    for side, goal in ik_goals(robot, 10 * repeat):
        problem = build_ik(side, goal, robot.q_home, seed=0, config=IKConfig())
        t0 = time.perf_counter()
        solve_ik(robot, problem)
        times.append((time.perf_counter() - t0) * 1e3)
    rows.append(("IK per goal (reachable goal, from home)", stats(times[1:])))
    # Collision check per configuration, in the Fig. 4 scene's world.
    gate = FeasibilityGate(robot, seed=0)
    scene = json.loads((ROOT / "examples" / "reach_occluded_fruit.json").read_text())
    from motion.camera import camera_from_scene
    from motion.scene3d import reconstruct

    geo = reconstruct(scene, camera_from_scene(scene, robot.T_base_head_camera))
    checker = CollisionWorld(robot, obstacles_from_scene(geo)).checker()
    rng = np.random.default_rng(1)
    lo, hi = np.asarray(robot.lower_rad), np.asarray(robot.upper_rad)
    qs = [rng.uniform(lo, hi) for _ in range(200 * repeat)]
    t_cc = []
    for q in qs:
        t0 = time.perf_counter()
        checker.is_free(q)
        t_cc.append((time.perf_counter() - t0) * 1e3)
    rows.append(("collision check per configuration (random q, stop at first)", stats(t_cc)))
    # OMPL planning: RRTConnect forced (no direct shortcut) around a sphere on the way.
    import pinocchio as pin

    q_goal = np.array(robot.q_home)
    q_goal[7:14] = [-0.9, -0.3, 0.4, -1.2, 0.2, 0.8, 0.0]
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, 0.5 * (np.asarray(robot.q_home) + q_goal))
    c = np.array(data.oMf[robot.arm("right").tcp_frame].translation)
    world = CollisionWorld(robot, [Obstacle(1, "fruit", "sphere", np.array([c, c]), 0.05)])
    cfg = PlanningConfig(direct_first=False, time_limit_s=2.0)
    t_pl = []
    for seed in range(repeat):
        t0 = time.perf_counter()
        plan_joint_path(robot, world.checker(), "right", robot.q_home, q_goal, seed, cfg)
        t_pl.append((time.perf_counter() - t0) * 1e3)
    rows.append(("OMPL RRTConnect + simplify + dense re-check (blocked straight path)",
                 stats(t_pl)))
    # Whole-plan feasibility on the example scenes, with the tilted tools (the default) and
    # with the camera-facing orientation only (--tool-tilts none), alternated in one run.
    paper = FeasibilityGate(robot, seed=0, config=MotionGateConfig(tool_tilts_deg=()))
    all_times: dict[str, list[float]] = {"tilts": [], "none": []}
    for name in EXAMPLES:
        sc = scene_from_json(json.loads((ROOT / "examples" / f"{name}.json").read_text()))
        plan = Plan.from_json(json.loads((ROOT / "examples" / f"{name}.plan.json").read_text()))
        for key, g in (("tilts", gate), ("none", paper)):
            verdict = "feasible" if g.screen_plan(plan, sc).feasible else "infeasible"
            t = timed(functools.partial(g.screen_plan, plan, sc), repeat)
            all_times[key] += t
            tag = "" if key == "tilts" else ", --tool-tilts none"
            rows.append((f"whole-plan feasibility: {name} ({verdict}{tag})", stats(t)))
    rows.append(("whole-plan feasibility: all example scenes", stats(all_times["tilts"])))
    rows.append(("whole-plan feasibility: all example scenes, --tool-tilts none",
                 stats(all_times["none"])))
    return rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=30)
    ap.add_argument("--robot", type=Path, default=RBY1, help="the RB-Y1 URDF (optional)")
    args = ap.parse_args(argv)
    models = [("embedded", build_robot(embedded_urdf(), "embedded"))]
    if args.robot.is_file():
        models.append(("RB-Y1 URDF", build_robot(args.robot.read_text(), str(args.robot))))
    import ompl
    import pinocchio

    print("## Motion layer (motion/)\n")
    print(f"Machine: {platform.machine()}, {platform.python_implementation()} "
          f"{platform.python_version()}, pinocchio {pinocchio.__version__}, "
          f"ompl {getattr(ompl, '__version__', '2.x')}; `python benchmarks/bench_motion.py "
          f"--repeat {args.repeat}`. Times in ms: median | p90 | samples.\n")
    print("| model | measurement | median ms | p90 ms | n |")
    print("|---|---|---|---|---|")
    for label, robot in models:
        for what, value in bench_model(robot, args.repeat):
            print(f"| {label} | {what} | {value} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
