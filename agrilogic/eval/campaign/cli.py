"""``agrilogic campaign``: closed-loop evaluation campaigns, sensitivity sweeps, replays.

``add_campaign_parser(subparsers)`` registers::

    agrilogic campaign --trials N --planner rules|asp|llm [--planner ...] [--decoding MODE ...]
                       [--perception gt|noise:PRESET[@SCALE]|sgg[:CHECKPOINT]] [--mix paper|NAME=COUNT,...]
                       [--seed S] --out DIR [--jobs K] [--executor local|ray] [--width W --height H]
                       [--arms robot|proxy] [--no-execute] [--confidence off|reobserve|conservative]
                       [--second-view [withheld|always]] [--loop single|closed] [--max-pushes N]
    agrilogic campaign sweep --preset PRESET --scales 0,0.5,1,1.5,2 --planner ... --out DIR
    agrilogic campaign replay RUN_DIR [--no-oracle] [--no-counterfactual] [--out DIR]
    agrilogic campaign operating-point --perception sgg[:MODEL] [--taus S,S,...] [--write] --out DIR

This module builds the parsers only (imported at every start-up, so it stays light); the
handlers are :mod:`agrilogic.eval.campaign.commands`, imported when one of these commands runs.
"""

from __future__ import annotations

import argparse
from types import ModuleType
from typing import Any

from agrilogic.cli.dispatch import Lazy
from agrilogic.cli.tilt_arg import AIM_CHOICES, AIM_HELP, tool_tilts
from agrilogic.cli.tilt_arg import HELP as TILTS_HELP
from agrilogic.confidence import MODES as CONFIDENCE_MODES
from agrilogic.planners.llm_options import DECODINGS, DEFAULT_MAX_REPAIRS, DEFAULT_TIMEOUT_S, MAX_RESPONSE_BYTES

#: --second-view's WHEN (agrilogic/eval/trial/second_view.py:WHEN; spelled here so start-up stays light).
SECOND_VIEW_WHEN = ("withheld", "always")

EPILOG = ("Writes OUT/trials.jsonl (one record per trial and planner, schema "
          "agrilogic/schemas/trial.schema.json), OUT/campaign.json and OUT/trials/<id>/rgb.png. "
          "Resumable: run the same command again after an interruption. Then: agrilogic report OUT. "
          "Exit codes: 0 done, 2 unusable input, 130 interrupted (what was written is kept).")


def _commands() -> ModuleType:
    # loaded on dispatch, so a command pays only for its own imports
    from agrilogic.eval.campaign import commands

    return commands


def _add_run_options(p: argparse.ArgumentParser, sweep: bool = False, validation: bool = False) -> None:
    """The options of a campaign; ``validation``: the operating-point command's defaults (seed 1,
    --perception sgg, decisions only)."""
    g = p.add_argument_group("trials")
    g.add_argument("--trials", type=int, default=None, metavar="N",
                   help="number of trials (default: one pass over the mix, 50 for 'paper'); a larger N "
                        "repeats the mix, reshuffled")
    g.add_argument("--planner", action="append", default=None, metavar="NAME",
                   help="rules | asp | llm; repeat (or comma-separate) to run several planners on the same "
                        "trials, paired (default: rules)")
    g.add_argument("--mix", default="paper", metavar="MIX",
                   help="ground-truth mix: 'paper' (11 harvest / 14 prune / 25 thin of 50, 14 cooperative) "
                        "or NAME=COUNT,... over the sim's scenarios (ripe_free, ripe_leaf_occluded, "
                        "ripe_stem_occluded, dense_unripe, dense_unripe_occluded, heavy_foliage, "
                        "heavy_foliage_occluded, nothing_to_do)")
    g.add_argument("--seed", type=int, default=1 if validation else 0, metavar="S",
                   help="campaign seed: trial k has seed S*100000+k (canopy, perception noise, sampling, "
                        f"motion restarts); default {1 if validation else 0}")
    if not sweep:
        g.add_argument("--perception", default="sgg" if validation else "gt", metavar="SPEC",
                       help="gt: the ground-truth scene graph; noise:PRESET[@SCALE]: the perception error "
                            "model (perfect, mild, paper_predcls, paper_sgcls, paper_sgdet; SCALE multiplies "
                            "its relation errors); sgg: the shipped simulated-canopy model (sim-motifs, SGDet from "
                            "the rendered image); sgg:CHECKPOINT: any trained model folder or name (default "
                            f"{'sgg' if validation else 'gt'})")
        g.add_argument("--relations", choices=("learned", "geometric", "fused"), default=None,
                       help="under --perception sgg, where the relations come from: learned (the model's head, "
                            "RGB only; the runs made before this option), geometric (the predicted boxes and the "
                            "rendered depth image) or fused (both, calibrated on validation trials; the "
                            "default); docs/perception.md")
        g.add_argument("--pixel-objects", default=None, metavar="MODEL",
                       help="under --perception sgg with depth relations: add the hidden fruits and leaves that a "
                            "per-pixel classifier finds and the detector missed (MODEL from 'agrilogic sim "
                            "pixel-model'; perception/pixels, docs/perception.md \"Objects from pixels\")")
    g.add_argument("--out", default=None, metavar="DIR", help="run directory (required)")
    g.add_argument("--bag", action="store_true",
                   help="also write each trial as ROS 2 recordings, DIR/trials/<pair>/bag/<planner>/: the "
                        "observation, the arms' joints while the plan ran and that planner's decision topics "
                        "(docs/ros.md; the 'ros' extra)")
    g = p.add_argument_group("simulation")
    g.add_argument("--width", type=int, default=320, help="camera image width [px] (default 320)")
    g.add_argument("--height", type=int, default=180, help="camera image height [px] (default 180)")
    g.add_argument("--arms", choices=("robot", "proxy"), default="robot",
                   help="robot: the motion layer's robot, plans screened by its feasibility gate (default); "
                        "proxy: the kinematic fingertip proxy, screened by its reach check")
    g.add_argument("--robot", default=None, metavar="PATH",
                   help="robot URDF (default: $AGRILOGIC_ROBOT, else the embedded model)")
    g.add_argument("--push-direction", choices=("clearing", "paper", "ranked"), default=None,
                   help="push geometry of the motion gate: clearing (the default under --loop single; the "
                        "occluder is moved out of the line of sight, motion/clearing.py), paper (Eq. 27) or ranked "
                        "(the default under --loop closed: every clearing candidate by its predicted clearance "
                        "calibrated on logged pushes, edge starts first, and "
                        "the other arm pushes when the kept push is not an edge start predicted to clear; "
                        "motion/clearing.py)")
    g.add_argument("--cart", choices=("reach", "push"), default="reach",
                   help="where the cart stops (agrilogic/sim/placement.py): reach (default) moves it from the "
                        "default stop only when the reference target is out of the arms' reach; push also moves it "
                        "in a trial whose reference push would start inside the leaf's box or is predicted not to "
                        "clear, to the first stop where the push ranks better (needs --arms robot)")
    g.add_argument("--tool-tilts", type=tool_tilts, default=None, metavar="DEG[,DEG]", help=TILTS_HELP)
    g.add_argument("--loop", choices=("single", "closed"), default="single",
                   help="single (default): the paper's protocol, one plan executed open loop; closed: after "
                        "every push the scene is rendered again and, while a leaf blocks the access rays, the "
                        "plan is revised (verified by clingo, screened by the motion gate) before the approach "
                        "(needs --arms robot; the look is the simulator's access rays under --perception gt, the "
                        "scene-graph model on the new image under --perception sgg)")
    g.add_argument("--max-pushes", type=int, default=3, metavar="N",
                   help="closed loop: the most pushes in a trial, the planned one included (1..5, default 3)")
    g.add_argument("--at-max-pushes", choices=("stop", "approach", "withdraw"), default="stop",
                   help="closed loop, after --max-pushes pushes without a clear view, or when the gate finds "
                        "no feasible revision: stop (default) before the approach, approach anyway (the gate "
                        "screened it; the record says approached_uncleared), or withdraw the pushing arm along "
                        "its own paths first and then approach (the record says withdrawn)")
    g.add_argument("--aim", choices=AIM_CHOICES, default=None,
                   help=AIM_HELP + "; none is the only choice under --perception sgg, whose look casts no access rays")
    if not validation:  # the operating point is chosen on decisions: its campaigns never execute
        g.add_argument("--no-execute", action="store_true",
                       help="stop after feasibility screening: decisions and validity only (records say "
                            "execution.skipped; the report shows execution metrics as 'not measured')")
    g = p.add_argument_group("FACTs and rules")
    if validation:  # what the command chooses (--taus)
        p.set_defaults(tau_det=None, no_execute=True)
    else:
        g.add_argument("--tau-det", type=float, default=None, metavar="S",
                       help="admission gate: drop objects scored below S (default: under --perception sgg the "
                            "model's operating point, chosen on validation trials (sim-motifs: 0.5); otherwise "
                            "0.05, the paper's Table 1)")
    g.add_argument("--k-rel", type=int, default=None, metavar="K",
                   help="admission gate: keep the top K relations (default: 100, the paper's; with "
                        "--perception gt every relation is kept: ground-truth graphs score every relation "
                        "1.0 and carry more than 100)")
    g.add_argument("--rules", action="append", default=[], metavar="DIR_OR_FILE",
                   help="extra .lp rules, added to the checks (repeatable); a file named like a packaged one is "
                        "refused (the campaign cannot replace a packaged rules file)")
    g.add_argument("-c", "--const", action="append", default=[], metavar="NAME=VALUE",
                   help="override a #const of the rules (repeatable)")
    g.add_argument("--confidence", choices=CONFIDENCE_MODES, default="off",
                   help="confidence-aware FACTs (off by default: the paper's protocol): reobserve = a plan whose "
                        "decision rests on an occluded relation scored below the band (-c confidence_band=500, "
                        "permille) is not executed, the trial's outcome is re-observe; conservative = the asp "
                        "planner first avoids such decisions (not with the rules planner)")
    g.add_argument("--second-view", nargs="?", const="withheld", default=None, choices=SECOND_VIEW_WHEN,
                   metavar="WHEN",
                   help="look again (the camera moved 0.12 m sideways, rendered again, perceived the same way), "
                        "fuse the two scene graphs by 3-D position and plan on the fused FACTs. withheld (the "
                        "default WHEN), with --confidence: instead of withholding a decision that rests on an "
                        "uncertain FACT; still uncertain: re-observe. always: every trial looks twice before "
                        "deciding; the second view adds only the fruits the first view missed (most often "
                        "behind a leaf), with its relations that name them and the occluded relations the first "
                        "view's depth gives them")
    g = p.add_argument_group("llm planner")
    g.add_argument("--decoding", action="append", default=None, choices=DECODINGS,
                   help="decoding mode(s) of the llm planner; repeat for several (each is its own planner "
                        "label, llm-MODE); default free")
    g.add_argument("--model", default=None, metavar="PATH", help="GGUF model (default: embedded Gemma 3 270M)")
    g.add_argument("--llm-url", default=None, metavar="URL", help="OpenAI-compatible API base instead of llama.cpp")
    g.add_argument("--max-repairs", type=int, default=DEFAULT_MAX_REPAIRS, metavar="N",
                   help=f"repairs after the first candidate ({DEFAULT_MAX_REPAIRS})")
    g.add_argument("--temperature", type=float, default=0.2, help="sampling temperature (0.2)")
    g.add_argument("--top-p", type=float, default=0.9, help="nucleus sampling top-p (0.9)")
    g.add_argument("--max-tokens", type=int, default=512, metavar="N", help="tokens per attempt (512)")
    g.add_argument("--n-ctx", type=int, default=8192, metavar="N",
                   help="context window [tokens] (8192: a ground-truth FACT set alone is ~2000 tokens)")
    g.add_argument("--llm-threads", type=int, default=None, metavar="N",
                   help="llama.cpp threads per worker, at most the CPUs of this machine (default: half the cores / "
                        "jobs, at least 1; ggml's threads spin-wait, so more threads than free cores is much slower)")
    g.add_argument("--llm-timeout", type=float, default=DEFAULT_TIMEOUT_S, metavar="S",
                   help=f"limit per attempt [s] ({DEFAULT_TIMEOUT_S:g}): with --llm-url a deadline on the whole "
                        f"HTTP request, whose response is capped at {MAX_RESPONSE_BYTES // 2**20} MiB; a timeout is "
                        "a failed attempt and makes a run non-reproducible")
    g = p.add_argument_group("running")
    g.add_argument("--jobs", type=int, default=1, metavar="K",
                   help="trials in parallel (default 1; at most the CPUs of this machine, unless --ray-address names a "
                        "cluster)")
    g.add_argument("--executor", choices=("local", "ray"), default="local",
                   help="local: worker processes on this machine (default); ray: Ray tasks (pip install ray)")
    g.add_argument("--ray-address", default=None, metavar="ADDR",
                   help="join this Ray cluster (default: start a local Ray instance with --jobs CPUs)")
    g.add_argument("--no-progress", action="store_true", help="no progress bar")


def add_campaign_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``campaign`` (and its ``sweep``, ``replay`` and ``operating-point`` subcommands)."""
    p: argparse.ArgumentParser = subparsers.add_parser(
        "campaign", help="run closed-loop evaluation trials in the simulated greenhouse",
        description="The paper's Section 4 protocol: N closed-loop trials (observe -> perception -> FACTs -> "
                    "plan -> verify/repair -> feasibility -> execute or abort), every planner on the same "
                    "trials, one JSON record per trial and planner.",
        epilog=EPILOG)
    _add_run_options(p)
    p.set_defaults(func=Lazy(_commands, "cmd_campaign"))
    sub = p.add_subparsers(dest="campaign_command", metavar="{sweep,replay,operating-point}")
    s = sub.add_parser(
        "sweep", help="sensitivity sweep: metrics as the perception error model's relation quality degrades",
        description="One campaign per relation-error scale of a perception preset (0 = no relation errors, "
                    "1 = the preset, 2 = doubled); writes OUT/sweep.json, sweep.md and sweep.png, and each "
                    "scale's campaign into OUT/q<SCALE>/ (resumable).",
        epilog="Exit codes: 0 done, 2 unusable input.")
    _add_run_options(s, sweep=True)
    s.add_argument("--preset", default="paper_sgdet",
                   help="perception error preset whose relation errors are scaled (default paper_sgdet)")
    s.add_argument("--scales", default="0,0.5,1,1.5,2", metavar="Q,Q,...",
                   help="relation-error scales (default 0,0.5,1,1.5,2)")
    s.add_argument("--no-plots", action="store_true", help="skip sweep.png")
    s.set_defaults(func=Lazy(_commands, "cmd_sweep"))
    r = sub.add_parser(
        "replay", help="interventional replay: re-plan on ground-truth FACTs, and on each flip's edited FACT",
        description="Oracle replay (every trial re-planned on the ground-truth FACTs, same planner and seed: "
                    "the decision headroom) and counterfactual replay (each cooperation flip re-planned with "
                    "the suspected occluded FACT added or removed: how many flips the edit resolves).",
        epilog="Writes OUT/replay.json and replay.md (default OUT = RUN_DIR/replay). A record that names rules, "
               "a robot, a model or a server is refused unless --rules/--robot/--model/--llm-url name them again "
               "or --trust-log is given (docs/threat-model.md). Exit codes: 0 done, 2 unusable input.")
    r.add_argument("run_dir", metavar="RUN_DIR", help="a campaign folder (or its trials.jsonl)")
    r.add_argument("--out", default=None, metavar="DIR", help="where to write (default RUN_DIR/replay)")
    r.add_argument("--planner", action="append", default=[], metavar="LABEL",
                   help="replay only these planner labels (rules, asp, llm-free ...)")
    r.add_argument("--no-oracle", action="store_true", help="skip the oracle replay")
    r.add_argument("--no-counterfactual", action="store_true", help="skip the counterfactual replay")
    t = r.add_argument_group("what the log names (a replay loads none of it unless named again or trusted)")
    t.add_argument("--rules", action="append", default=None, metavar="DIR_OR_FILE",
                   help="re-plan with these rules (repeatable), in place of the rules the log names")
    t.add_argument("--robot", default=None, metavar="PATH", help="robot URDF, in place of the log's")
    t.add_argument("--model", default=None, metavar="PATH", help="GGUF model, in place of the log's")
    t.add_argument("--llm-url", default=None, metavar="URL", help="OpenAI-compatible server, in place of the log's")
    t.add_argument("--trust-log", action="store_true",
                   help="use the rules, robot, model and server the log names (only for a log you trust: it "
                        "makes the replay load those files and contact that host)")
    r.set_defaults(func=Lazy(_commands, "cmd_replay"))
    o = sub.add_parser(
        "operating-point", help="choose a scene-graph model's tau_det on validation trials",
        description="One --perception gt campaign and one --perception sgg[:MODEL] --tau-det S campaign per S "
                    "of --taus, on the same trials (decisions only: --no-execute; default --seed 1, not the "
                    "test trials of seed 0); the decision agreement (task, target and cooperation planned on "
                    "the model's graph against the ground truth's) per S and planner, and the S with the "
                    "highest mean. --write records it as the model's operating point (config.json), which "
                    "'sgg predict' and 'campaign --perception sgg' use when no --tau-det is given.",
        epilog="Writes OUT/operating_point.json and operating_point.md, and each campaign into OUT/gt/ and "
               "OUT/tau<S>/ (resumable). Exit codes: 0 done, 2 unusable input.")
    _add_run_options(o, validation=True)
    o.add_argument("--taus", default=",".join(f"{t:g}" for t in (0.05, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8)),
                   metavar="S,S,...", help="the tau_det values to try (default 0.05,0.2,0.3,...,0.8)")
    o.add_argument("--write", action="store_true",
                   help="record the chosen tau_det in the model's config.json (its operating point)")
    o.set_defaults(func=Lazy(_commands, "cmd_operating_point"))
    return p
