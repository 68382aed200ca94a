"""The handlers of ``agrilogic sim scene|run|view``: make a scene bundle, execute a plan in it,
look at a trial.

Their parsers are built in :mod:`agrilogic.sim.cli`, which imports this module only when one of
these commands runs. Each handler takes the parsed arguments and returns an exit code; bad input
raises :class:`agrilogic.errors.InputError`, which the main CLI prints as one line (exit 2).
``sim run`` exits 0 when the trial succeeded and 1 when it failed or aborted.
"""

from __future__ import annotations

import argparse
import dataclasses
import io
import json
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError
from agrilogic.facts import build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.plan import Plan
from agrilogic.scene import load_scene, scene_from_json
from agrilogic.sim.bundle import Bundle, generate_scene, read_bundle, rebuild_scene, write_bundle
from agrilogic.sim.canopy import get_scenario
from agrilogic.sim.execute import execute_plan
from agrilogic.sim.gl import check_mujoco_gl
from agrilogic.sim.outcome import ExecConfig, Outcome, failure_reasons
from agrilogic.sim.perceived import ground_perceived
from agrilogic.sim.push_loop import aim_for, push_direction_for
from agrilogic.sim.robot_plan import load_arms
from agrilogic.verify import Verifier

if TYPE_CHECKING:
    from agrilogic.facts import FactSet
    from agrilogic.ros.sim_bag import JointRecorder
    from agrilogic.sim.push_loop import LoopConfig

TRIAL_DIR = "trial"


def _headless() -> None:
    check_mujoco_gl()  # egl when unset; a value MuJoCo would refuse at import is one line, exit 2


def cmd_scene(args: argparse.Namespace) -> int:
    _headless()
    get_scenario(args.scenario)
    scene = generate_scene(args.seed, args.scenario, args.width, args.height)
    try:
        out = write_bundle(scene, args.out)
    finally:
        scene.close()
    lab = scene.labels
    print(f"{out}: {scene.graph['scene_id']} {args.scenario} variant "
          f"{scene.graph['sim']['variant']}: task={lab['task']} "
          f"cooperation={lab['cooperation']} target={lab['target_id']} "
          f"({len(scene.graph['objects'])} objects, "
          f"{len(scene.graph['relations'])} relations)")
    return 0


def cmd_pixel_model(args: argparse.Namespace) -> int:
    from agrilogic.sim.pixel_frames import frames, parse_seeds
    from perception.pixels import net

    first, last = parse_seeds(args.seeds)
    if args.steps < 1:
        raise InputError("--steps", f"must be at least 1, got {args.steps}")
    out = Path(args.out)
    if out.is_dir():
        raise InputError("MODEL", f"{out} is a folder; give the model file to write")
    _headless()
    t0 = time.perf_counter()
    shown = list(frames(first, last, args.width, args.height, log=print))
    print(f"{len(shown)} labelled frames in {time.perf_counter() - t0:.0f} s; training {args.steps} steps", flush=True)
    model = net.train(shown, args.steps, seed=args.train_seed, log=lambda line: print(line, flush=True))
    net.save(model, out)
    print(f"{out}: pixel model ({len(shown)} frames of seeds {first}-{last - 1}, {args.steps} steps) "
          f"in {time.perf_counter() - t0:.0f} s")
    return 0


def _read_plan(path: str) -> dict[str, object]:
    p = Path(path)
    if not p.is_file():
        raise InputError(path, "plan file not found")
    try:
        plan = json.loads(p.read_text())
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}:{exc.lineno}", f"invalid JSON ({exc.msg})") from None
    if not isinstance(plan, dict):
        raise InputError(path, "a plan must be a JSON object")
    return plan


def cmd_run(args: argparse.Namespace) -> int:
    _headless()
    bundle = read_bundle(args.bundle)
    plan = _read_plan(args.plan)
    scene = dict(bundle.scene) if args.scene is None else _perceived(args.scene, bundle)
    if args.bag:  # checked before the trial runs: a recording is never overwritten
        from agrilogic.ros.writer import check_new  # the ros extra, only with --bag

        check_new(Path(args.bag))
    rejected = _verify(scene, plan)
    if rejected is not None:
        _bag(args, bundle, scene, plan, rejected)
        return _report(args, rejected)
    typed = Plan.from_json(plan)  # the verifier passed it, so it is schema-valid
    admitted = scene_from_json(dict(scene), "scene.json")  # the plan's ids refer to it: the bundle's or the perceived
    loop = _loop(args, scene, typed)
    arms = None
    if args.arms == "robot":
        arms = load_arms(args.robot, args.seed)
    sim = rebuild_scene(bundle, args.arms, arms.mjcf if arms else None)
    try:
        if not args.no_record and not args.frame_every > 0:
            raise InputError("--frame-every", f"must be > 0 s, got {args.frame_every}")
        cfg = ExecConfig(frame_every_s=0.0 if args.no_record else args.frame_every)
        gate = None
        if arms is not None:
            config = dataclasses.replace(arms.gate.config, push_direction=push_direction_for(
                str(getattr(args, "loop", "single")), args.push_direction))
            if args.tool_tilts is not None:
                config = dataclasses.replace(config, tool_tilts_deg=args.tool_tilts)
            gate = dataclasses.replace(arms.gate, config=config)
        if args.bag:
            from agrilogic.ros.sim_bag import JointRecorder  # the ros extra, only with --bag

            with JointRecorder(sim) as recorder:
                outcome = execute_plan(sim, typed, cfg, gate=gate, loop=loop, scene=admitted)
        else:
            recorder, outcome = None, execute_plan(sim, typed, cfg, gate=gate, loop=loop, scene=admitted)
    finally:
        sim.close()
    _bag(args, bundle, scene, plan, outcome, recorder, cfg.frame_every_s)
    trial = bundle.path / TRIAL_DIR
    trial.mkdir(exist_ok=True)
    if outcome.frames:
        buf = io.BytesIO()  # serialised in memory, then written atomically
        np.savez_compressed(buf, frames=np.stack(outcome.frames))
        write_atomic(trial / "frames.npz", buf.getvalue())
    elif (trial / "frames.npz").exists():
        (trial / "frames.npz").unlink()
    return _report(args, outcome, bundle.path, cfg)


def _bag(args: argparse.Namespace, bundle: Bundle, scene: dict[str, object], plan: dict[str, object],
         outcome: Outcome, recorder: JointRecorder | None = None, frame_every_s: float = 0.0) -> None:
    """``--bag OUT``: the trial as a ROS 2 recording (agrilogic/ros/sim_bag.py)."""
    if not args.bag:
        return
    from agrilogic.ros.sim_bag import write_trial  # the ros extra, only with --bag

    write_trial(Path(args.bag), bundle, scene, plan, outcome.to_json(), recorder, outcome.frames, frame_every_s,
                args.depth_encoding)


def _perceived(path: str, bundle: Bundle) -> dict[str, object]:
    """A perceived scene of the bundle's image, checked and grounded in the bundle's simulation."""
    checked = load_scene(path)  # one-line errors for a malformed scene
    raw = checked.to_json()
    return dict(ground_perceived(raw, bundle.scene, bundle.depth_m))


def _facts(scene: dict[str, object]) -> FactSet:
    # ground-truth graphs score every relation 1.0: keep them all (K_rel as large as the graph)
    relations = scene.get("relations") or []
    return build_facts(scene_from_json(dict(scene), "scene.json"),
                       AdmissionConfig(k_rel=max(100, len(relations))))  # type: ignore[arg-type]


def _loop(args: argparse.Namespace, scene: dict[str, object], plan: Plan) -> LoopConfig:
    """--loop/--max-pushes: the closed loop's revisions are verified on the scene's FACTs."""
    from agrilogic.sim.revise import check_max_pushes, loop_config  # the trial's reviser, only with --loop

    loop, max_pushes = str(getattr(args, "loop", "single")), int(getattr(args, "max_pushes", 3))
    check_max_pushes(max_pushes)
    if loop == "closed" and args.arms != "robot":
        raise InputError("--loop closed", "the look after a push needs the robot's arms (--arms robot)")
    return loop_config(loop, max_pushes, (), (), _facts(scene), plan, str(getattr(args, "at_max_pushes", "stop")),
                       aim_for(loop, getattr(args, "aim", None)))


def _verify(scene: dict[str, object], plan: dict[str, object]) -> Outcome | None:
    """The verifier's verdict first (asp/verify/*.lp, the one definition of validity): an
    invalid plan is never executed; returns the abort outcome, or None when the plan is valid."""
    check = Verifier().check(_facts(scene), plan)
    if check.valid:
        return None
    reasons = tuple(f"{v.category}/{v.code}: {v.message}" for v in check.errors)
    return Outcome("abort", False, False, True, reasons, (), (), 0.0, None, None,
                   abort_code="invalid_plan")


def _report(args: argparse.Namespace, outcome: Outcome, bundle_path: Path | None = None,
            config: ExecConfig | None = None) -> int:
    """Write trial/outcome.json and print the outcome (a failure with the criteria it missed,
    :func:`failure_reasons`, judged with ``config``); exit 0 only on success."""
    trial = (bundle_path or Path(args.bundle)) / TRIAL_DIR
    trial.mkdir(exist_ok=True)
    write_atomic(trial / "outcome.json", json.dumps(outcome.to_json(), indent=2) + "\n")
    if args.json:
        print(json.dumps(outcome.to_json(), indent=2))
    else:
        steps = ", ".join(f"{a.primitive}({a.arm}, {a.object_id}): "
                          f"{'reached' if a.reached else f'missed by {a.error_m:.3f} m'}"
                          for a in outcome.actions)
        extra = (f"; aborted ({outcome.abort_code}): {'; '.join(outcome.abort_reasons)}"
                 if outcome.aborted else "")
        events = f"; safety events: {len(outcome.events)}" if outcome.events else ""
        missed = failure_reasons(outcome, config or ExecConfig())
        extra += f"; failure: {'; '.join(missed)}" if missed else ""
        arms_text = outcome.robot or "kinematic proxy"
        print(f"{outcome.outcome} in {outcome.time_s:.2f} s simulated with {arms_text} "
              f"({steps}){events}{extra}")
    return 0 if outcome.success else 1


def cmd_view(args: argparse.Namespace) -> int:
    from PIL import Image  # optional extra (sim): only the GIF needs it

    bundle = read_bundle(args.bundle)
    out = Path(args.out) if args.out else bundle.path / "view.gif"
    frames_file = bundle.path / TRIAL_DIR / "frames.npz"
    if frames_file.is_file():
        frames = [Image.fromarray(f) for f in np.load(frames_file)["frames"]]
        duration = 100
    else:
        depth = bundle.depth_m
        valid = depth[depth > 0]
        lo, hi = (float(valid.min()), float(valid.max())) if valid.size else (0.0, 1.0)
        grey = (255 * (1 - np.clip((depth - lo) / max(1e-6, hi - lo), 0, 1))).astype(np.uint8)
        grey[depth <= 0] = 0
        frames = [Image.fromarray(np.asarray(bundle.rgb)),
                  Image.fromarray(np.stack([grey] * 3, axis=-1))]
        preview = bundle.path / "preview.png"
        if preview.is_file():
            frames.append(Image.open(preview).convert("RGB").resize(frames[0].size))
        duration = 1200
    gif = io.BytesIO()  # always a GIF (the help says so), written whole or not at all
    frames[0].save(gif, format="GIF", save_all=True, append_images=frames[1:], duration=duration, loop=0)
    try:
        write_atomic(out, gif.getvalue())
    except OSError as exc:
        raise InputError(str(out), f"cannot write GIF ({exc.strerror})") from None
    print(f"{out}: {len(frames)} frames")
    return 0
