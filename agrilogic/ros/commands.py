"""The handlers of ``agrilogic bag info|plan``; their parser is :mod:`agrilogic.ros.cli`.

Bad input raises :class:`agrilogic.errors.InputError` (one line naming the topic or file, exit 2).
``bag plan`` exits 0 when every frame was planned and the recording written (whatever the
verdicts: they are in the recording and in OUT/frames.jsonl), 130 when interrupted (the frames
decided so far stay in OUT.partial/ for the next run of the same command).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypedDict

from agrilogic.errors import InputError
from agrilogic.jsonio import JsonObject
from agrilogic.ros import topics as t
from agrilogic.ros.frames import Scan, frame_key, load_frames, scan
from agrilogic.ros.reader import Recording, open_recording
from agrilogic.ros.writer import PartStore, check_new, write_recording

SUMMARY_FORMAT = "agrilogic.bag.frame/1"


class TopicJson(TypedDict):
    """One topic of ``bag info --json``."""

    name: str
    type: str
    count: int


class BagInfoJson(TypedDict):
    """``bag info --json``: the recording's span [s], its topics and the input topics chosen."""

    path: str
    start_s: float
    end_s: float
    duration_s: float
    messages: int
    topics: list[TopicJson]
    inputs: dict[str, str | None]


class DecisionJson(TypedDict):
    """A frame's decision in its summary line."""

    task: str | None
    target_id: int | None
    cooperation: bool | None


class FrameSummaryJson(TypedDict):
    """One line of ``OUT/frames.jsonl`` (:func:`_summary`)."""

    format: str
    frame: int
    of: int
    scene_id: str
    stamp_ns: int
    time_s: float
    log_ns: int
    objects: int
    relations: int
    planner: str | None
    decision: DecisionJson | None
    accepted: bool
    valid: bool | None
    outcome: str | None
    failure: str | None
    violations: list[str]
    feasible: bool | None
    timing_ms: dict[str, float]


def _inputs(rec: Recording, args: argparse.Namespace, need: bool) -> dict[str, str | None]:
    return t.select_inputs(rec.topics(), args.rgb, args.depth, args.camera_info,
                           getattr(args, "depth_camera_info", None), need=need)


def cmd_bag_info(args: argparse.Namespace) -> int:
    with open_recording(args.bag) as rec:
        topics = rec.topics()
        chosen = _inputs(rec, args, need=False)
        start, end = rec.start_ns, rec.end_ns
    info: BagInfoJson = {
            "path": str(args.bag), "start_s": start / 1e9, "end_s": end / 1e9, "duration_s": (end - start) / 1e9,
            "messages": sum(x.count for x in topics.values()),
            "topics": [{"name": x.name, "type": x.msgtype, "count": x.count} for x in topics.values()],
            "inputs": {"rgb": chosen["rgb"], "depth": chosen["depth"], "camera_info": chosen["info"]}}
    if args.json:
        sys.stdout.write(json.dumps(info, indent=2) + "\n")
        return 0
    width = max([len(x.name) for x in topics.values()] + [5])
    lines = [f"{args.bag}: {info['messages']} messages, {info['duration_s']:.3f} s "
             f"(stamps {info['start_s']:.3f} to {info['end_s']:.3f} s)"]
    lines += [f"  {x.name:<{width}}  {x.count:>6}  {x.msgtype}" for x in topics.values()]
    for role, label, flag in (("rgb", "colour image", "--rgb"), ("depth", "depth image", "--depth"),
                              ("camera_info", "camera info", "--camera-info")):
        lines.append(f"{label + ':':14s}{info['inputs'][role] or f'(none found; name one with {flag} TOPIC)'}")
    sys.stdout.write("\n".join(lines) + "\n")
    return 0


def _options(args: argparse.Namespace, bag: Path, sc: Scan) -> JsonObject:
    """What the partial results depend on: a resumed run must have the same."""
    keep = ("planner", "checkpoint", "tau_det", "k_rel", "rules", "const", "confidence", "alternatives",
            "feasibility", "robot", "motion_seed", "tool_tilts", "tolerance", "at", "every", "relations")
    opts = {k: getattr(args, k, None) for k in keep}
    opts["tool_tilts"] = list(opts["tool_tilts"]) if opts["tool_tilts"] is not None else None
    return {"format": "agrilogic.bag.run/1", "bag": str(bag.resolve()),
            "topics": {role: topic for role, topic in sc.topics.items()}, "frames": len(sc.refs),
            "options": json.loads(json.dumps(opts, default=str))}


def _summary(number: int, total: int, ref_log_ns: int, start_ns: int, decision: dict[str, Any]) -> FrameSummaryJson:
    """One line of OUT/frames.jsonl (the trial-record style: config, decision, verdict, timing)."""
    result, verdict = decision["result"], decision["verdict"]
    plan = result.get("plan") or {}
    motion = decision.get("motion")
    return {"format": SUMMARY_FORMAT, "frame": number, "of": total, "scene_id": decision["scene"]["scene_id"],
            "stamp_ns": decision["stamp_ns"], "time_s": round((decision["stamp_ns"] - start_ns) / 1e9, 6),
            "log_ns": ref_log_ns, "objects": len(decision["scene"].get("objects", [])),
            "relations": len(decision["scene"].get("relations", [])), "planner": result.get("planner"),
            "decision": {"task": plan.get("task"), "target_id": plan.get("target_id"),
                         "cooperation": plan.get("cooperation")} if plan else None,
            "accepted": verdict["accepted"], "valid": verdict.get("valid"), "outcome": verdict.get("outcome"),
            "failure": verdict.get("failure"),
            "violations": [f"{v['category']}/{v['code']}" for v in verdict.get("violations", [])],
            "feasible": None if motion is None else motion.get("feasible"), "timing_ms": decision["timings_ms"]}


def cmd_bag_plan(args: argparse.Namespace) -> int:
    from agrilogic.ros.decisions import decision_messages

    bag, out = Path(args.bag), Path(args.out)
    check_new(out)
    with open_recording(bag) as rec:
        sc = scan(rec, _inputs(rec, args, need=True), args.at or (), args.every, args.tolerance)
        if not sc.refs:
            raise InputError(str(sc.topics["rgb"]), "no colour frame selected")
        store = PartStore(out, _options(args, bag, sc))
        todo = [r for r in sc.refs if store.get(frame_key(r)) is None]
        if len(todo) < len(sc.refs) and not args.quiet:
            print(f"bag plan: resuming: {len(sc.refs) - len(todo)} of {len(sc.refs)} frames already decided "
                  f"in {store.root}", file=sys.stderr)
        if todo:
            from agrilogic.ros.pipeline import FramePipeline, plan_frame  # loads the model and the planner

            pipeline = FramePipeline(args)
            t0 = time.perf_counter()
            for n, (ref, frame) in enumerate(load_frames(rec, sc, todo), start=1):
                decision = plan_frame(pipeline, frame).to_json()
                summary = _summary(ref.number, len(sc.refs), ref.rgb.log_ns, rec.start_ns, decision)
                store.put(frame_key(ref), {"log_ns": ref.rgb.log_ns, "summary": summary, "decision": decision})
                if not args.quiet:
                    rate = n / max(1e-9, time.perf_counter() - t0)
                    d: Mapping[str, object] = summary["decision"] or {}
                    # a terminal gets one line redrawn in place, a log one line per frame
                    tty = sys.stderr.isatty()
                    print(("\r\033[K" if tty else "") + f"bag plan: frame {ref.number + 1}/{len(sc.refs)} at "
                          f"{summary['time_s']:.3f} s: {d.get('task', '-')} {d.get('target_id', '')} "
                          f"{'accepted' if summary['accepted'] else 'not accepted'} ({rate:.2f} frames/s)",
                          end="" if tty and n < len(todo) else "\n", file=sys.stderr, flush=True)
        parts = [store.get(frame_key(r)) for r in sc.refs]
        if any(p is None for p in parts):  # a part vanished under us: never write an incomplete recording
            raise InputError(str(store.root), "a decided frame could not be read back; run the command again")
        items = [(int(p["log_ns"]), topic, msg) for p in parts if p is not None
                 for topic, msg in decision_messages(p["decision"])]
        copy = rec.raw_messages() if args.copy_inputs else None
        if args.copy_inputs and not rec.is_ros2:
            raise InputError(str(bag), "--copy-inputs needs a ROS 2 recording (this is a ROS 1 bag)")
        ours = sorted({topic for _, topic, _ in items})
        write_recording(out, items, [p["summary"] for p in parts if p is not None], copy, skip_topics=ours)
    store.remove()
    accepted = sum(1 for p in parts if p is not None and p["summary"]["accepted"])
    n = len(parts)
    print(f"{out}: {n} frame{'s' * (n != 1)} planned, {accepted} plan{'s' * (accepted != 1)} accepted; "
          f"summary in {out}/frames.jsonl")
    return 0
