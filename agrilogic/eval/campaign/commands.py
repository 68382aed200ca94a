"""The handlers of ``agrilogic campaign``, ``campaign sweep`` and ``campaign replay``.

Their parsers are built in :mod:`agrilogic.eval.campaign.cli`, which imports this module only
when one of these commands runs. Each handler returns the exit code and raises
:class:`~agrilogic.errors.InputError` for unusable input (the main CLI prints it as one line
and exits 2).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import TypedDict

from agrilogic.errors import InputError
from agrilogic.eval.campaign.definition import Campaign
from agrilogic.eval.campaign.executors import Executor, make_executor
from agrilogic.eval.campaign.runner import run_campaign
from agrilogic.eval.campaign.signals import Terminated, as_interrupt
from agrilogic.eval.campaign.sweep import run_sweep, sweep_markdown
from agrilogic.eval.records.labels import shown_lines
from agrilogic.eval.replay.summary import replay_run, to_markdown
from agrilogic.eval.replay.trust import Trust
from agrilogic.eval.trial.spec import PlannerSpec, TrialConfig, default_tau_det, parse_perception
from agrilogic.planners.base import PLANNER_NAMES
from agrilogic.planners.llm_options import check_sampling, check_threads, check_url
from agrilogic.sim.push_loop import aim_for, push_direction_for
from agrilogic.sim.revise import check_max_pushes
from perception.relations.source import resolve_source


def _planners(args: argparse.Namespace) -> tuple[PlannerSpec, ...]:
    names: list[str] = []
    for item in args.planner or ["rules"]:
        names.extend(n.strip() for n in item.split(",") if n.strip())
    jobs = max(1, args.jobs)
    if "llm" in names:  # one line before any trial runs (a worker would record it trial by trial)
        check_threads(args.llm_threads)
        check_sampling(args.temperature, args.top_p)
        if args.llm_url:
            check_url(args.llm_url)
    threads = args.llm_threads or max(1, (os.cpu_count() or 2) // 2 // jobs)
    llm = {"model_path": args.model, "url": args.llm_url, "max_repairs": args.max_repairs,
           "temperature": args.temperature, "top_p": args.top_p, "max_tokens": args.max_tokens,
           "n_ctx": args.n_ctx, "n_threads": threads, "timeout_s": args.llm_timeout}
    out: list[PlannerSpec] = []
    for name in dict.fromkeys(names):
        if name not in PLANNER_NAMES:
            raise InputError("--planner", f"unknown planner {name!r} (expected one of: {', '.join(PLANNER_NAMES)})")
        if name == "llm":
            out.extend(PlannerSpec("llm", d, llm) for d in dict.fromkeys(args.decoding or ["free"]))
        else:
            out.append(PlannerSpec(name))
    return tuple(out)


def campaign_from_args(args: argparse.Namespace, perception: str | None = None) -> Campaign:
    if args.out is None:
        raise InputError("--out", "give the run directory, e.g. --out runs/NAME")
    perception = perception or args.perception
    tau_det = args.tau_det if args.tau_det is not None else default_tau_det(perception)
    relations = _relations(args, perception)
    trial = TrialConfig(perception=perception, mix=args.mix, width=args.width,
                        height=args.height, arms=args.arms, robot=args.robot, execute=not args.no_execute,
                        push_direction=push_direction_for(str(getattr(args, "loop", "single")), args.push_direction),
                        tool_tilts_deg=args.tool_tilts, cart=_cart(args),
                        tau_det=tau_det, k_rel=args.k_rel, constants=tuple(args.const),
                        rules=tuple(args.rules), confidence=args.confidence,
                        **_second_view(args, perception),
                        relations=relations, **_pixel_objects(args, relations),
                        **_loop(args, perception), bag=_bag(args))
    return Campaign(args.trials, _planners(args), trial, args.seed)


def _cart(args: argparse.Namespace) -> str:
    """--cart reach|push (agrilogic/eval/trial/observe.py): parking for a push needs the gate's push ranking."""
    cart = str(getattr(args, "cart", "reach"))
    if cart == "push" and getattr(args, "arms", "robot") != "robot":
        raise InputError("--cart push", "parking the cart for a push needs the robot's arms and motion gate "
                         "(--arms robot)")
    return cart


class _LoopOptions(TypedDict):
    """The trial options of the push loop (:class:`~agrilogic.eval.trial.spec.TrialConfig`'s fields)."""

    loop: str
    max_pushes: int
    at_max_pushes: str
    aim: str


def _loop(args: argparse.Namespace, perception: str) -> _LoopOptions:
    """--loop and --max-pushes (agrilogic/sim/push_loop.py); the closed loop looks with ground truth (the
    simulator's access rays) or with the scene-graph model on the new image (agrilogic/eval/trial/look.py)."""
    loop, max_pushes = str(getattr(args, "loop", "single")), int(getattr(args, "max_pushes", 3))
    check_max_pushes(max_pushes)
    if loop == "closed" and parse_perception(perception)[0] == "noise":
        raise InputError("--loop closed", "the look after a push is the simulator's (--perception gt) or the "
                         f"scene-graph model's on the new image (--perception sgg), got {perception!r}")
    if loop == "closed" and getattr(args, "arms", "robot") != "robot":
        raise InputError("--loop closed", "the look after a push needs the robot's arms (--arms robot)")
    return {"loop": loop, "max_pushes": max_pushes, "at_max_pushes": str(getattr(args, "at_max_pushes", "stop")),
            "aim": aim_for(loop, getattr(args, "aim", None),
                           "robot" if parse_perception(perception)[0] == "sgg" else "simulator")}


class _SecondViewOptions(TypedDict):
    second_view: bool
    second_view_when: str


def _second_view(args: argparse.Namespace, perception: str) -> _SecondViewOptions:
    """--second-view [withheld|always] (agrilogic/eval/trial/second_view.py): a perception that can err;
    withheld also needs --confidence."""
    when = getattr(args, "second_view", None)
    when = "withheld" if when is True else when  # a namespace built by hand may still say True
    if when is None:
        return {"second_view": False, "second_view_when": "withheld"}
    if when == "withheld" and getattr(args, "confidence", "off") == "off":
        raise InputError("--second-view", "the second view is taken when a decision rests on an uncertain FACT: "
                                          "give --confidence reobserve (or conservative), or --second-view always")
    if parse_perception(perception)[0] == "gt":
        raise InputError("--second-view", "the ground truth sees everything: give --perception sgg (or noise:PRESET)")
    return {"second_view": True, "second_view_when": str(when)}


def _relations(args: argparse.Namespace, perception: str) -> str:
    """--relations: given, or under sgg the shipped default (perception/relations/source.py), else learned."""
    sgg = parse_perception(perception)[0] == "sgg"
    relations = resolve_source(getattr(args, "relations", None), sgg)
    if relations != "learned" and not sgg:
        raise InputError("--relations", f"{relations} relations replace a scene-graph model's: give --perception "
                                        f"sgg or sgg:MODEL, got {perception!r}")
    return relations


class _PixelOptions(TypedDict):
    pixel_objects: str | None
    pixel_objects_sha256: str | None


def _pixel_objects(args: argparse.Namespace, relations: str) -> _PixelOptions:
    """--pixel-objects MODEL (perception/pixels): under sgg with depth relations (``relations``, from
    :func:`_relations`); the file is loaded once here, so a bad one is one line before any trial runs,
    and its sha256 is part of the trial definition."""
    path = getattr(args, "pixel_objects", None)
    if path is None:
        return {"pixel_objects": None, "pixel_objects_sha256": None}
    if relations == "learned":
        raise InputError("--pixel-objects", "added objects get their relations from the depth image: give "
                                            "--perception sgg with --relations geometric or fused (the default)")
    from perception.pixels.net import load  # imports torch (the perception extra)
    from perception.shipped import sha256_of

    load(Path(path))
    return {"pixel_objects": str(path), "pixel_objects_sha256": sha256_of(Path(path))}


def _bag(args: argparse.Namespace) -> bool:
    if getattr(args, "bag", False):  # the ros extra, checked before any trial runs
        from agrilogic.ros.messages import typestore

        typestore()
    return bool(getattr(args, "bag", False))


def _executor(args: argparse.Namespace) -> Executor:
    return make_executor(args.executor, args.jobs, args.ray_address)


def cmd_campaign(args: argparse.Namespace) -> int:
    """Run or continue the campaign; prints where the records went."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    campaign = campaign_from_args(args)
    executor = _executor(args)
    try:
        with as_interrupt():  # SIGTERM and SIGHUP end it like Ctrl-C (campaign/signals.py)
            result = run_campaign(campaign, args.out, executor, progress=not args.no_progress)
    except KeyboardInterrupt as exc:
        how = f"stopped by {exc}" if isinstance(exc, Terminated) else "interrupted"
        print(f"agrilogic: campaign {how}; the records written so far are in {Path(args.out) / 'trials.jsonl'}; "
              "run the same command again to continue", file=sys.stderr)
        return 130
    rate = f"{result.trials_per_min:.1f}" if result.written else "-"
    print(f"{result.log}: {result.written} new record(s), {result.skipped} already there, "
          f"{result.total} in all ({', '.join(result.labels)}) in {result.seconds:.1f} s ({rate} records/min)")
    if result.repaired_bytes:
        print(f"  repaired a torn last line ({result.repaired_bytes} bytes dropped)")
    if result.duplicates:
        print(f"  resume: {result.duplicates}")
    if len(result.labels) > 1 or result.views:
        print(f"  report: agrilogic report {result.out}  (one section per planner; one planner: "
              f"--planner {result.labels[0]})")
    else:
        print(f"  report: agrilogic report {result.out}")
    return 0


def _scales(text: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise InputError("--scales", f"expected numbers separated by commas, got {text!r}") from None


def cmd_sweep(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    parse_perception(f"noise:{args.preset}")
    campaign = campaign_from_args(args, perception=f"noise:{args.preset}")
    result = run_sweep(campaign, args.preset, _scales(args.scales), args.out,
                       executor_factory=lambda: _executor(args), progress=not args.no_progress,
                       plots=not args.no_plots)
    sys.stdout.write(sweep_markdown(result))
    out = Path(args.out)
    print(f"wrote {out / 'sweep.json'}, {out / 'sweep.md'}" + (f", {result['plot']}" if result.get("plot") else ""))
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    os.environ.setdefault("MUJOCO_GL", "egl")
    trust = Trust(args.trust_log, None if args.rules is None else tuple(args.rules), args.robot, args.model,
                  args.llm_url)
    summary = replay_run(args.run_dir, args.out, oracle=not args.no_oracle,
                         counterfactual=not args.no_counterfactual, planners=args.planner, trust=trust)
    sys.stdout.write(shown_lines(to_markdown(summary)))  # labels and ids come from the log
    print("wrote " + ", ".join(summary["written"]))
    return 0


def _taus(text: str) -> tuple[float, ...]:
    try:
        return tuple(float(t) for t in text.split(",") if t.strip())
    except ValueError:
        raise InputError("--taus", f"expected comma-separated numbers, got {text!r}") from None


def cmd_operating_point(args: argparse.Namespace) -> int:
    """Run the validation campaigns, print the agreement table and the chosen tau_det."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from agrilogic.eval.campaign.operating_point import (
        operating_point_markdown,
        run_operating_point,
        write_operating_point,
    )

    taus = _taus(args.taus)
    campaign = campaign_from_args(args)
    result = run_operating_point(campaign, taus, args.out, executor_factory=lambda: _executor(args),
                                 progress=not args.no_progress)
    sys.stdout.write(operating_point_markdown(result))
    out = Path(args.out)
    print(f"wrote {out / 'operating_point.json'}, {out / 'operating_point.md'}")
    if args.write:
        print(f"wrote operating_point (tau_det {result['tau_det']:g}) to {write_operating_point(result)}")
    return 0
