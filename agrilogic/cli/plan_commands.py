"""The handlers of ``agrilogic plan`` and ``agrilogic motion``: the commands that run a planner
or the motion gate. Each returns an exit code; errors are typed.

Their parsers are built in :mod:`agrilogic.cli`, which imports this module only when one of
these commands runs; the scene, rules and plan inputs are read as in :mod:`agrilogic.cli.commands`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from agrilogic import confidence
from agrilogic.cli import commands
from agrilogic.cli.gate_args import gate_from_args
from agrilogic.cli.plan_text import plan_text, verdict_line
from agrilogic.errors import InputError
from agrilogic.gate_notice import dropped_reads, notice_line
from agrilogic.planners.base import OUTCOME_REOBSERVE, FeasibilityCallback, Planner
from agrilogic.planners.factory import PlannerConfig, make_planner
from agrilogic.planners.llm import LLMOptions
from agrilogic.planners.llm.cli_args import llm_options_from_args
from agrilogic.scene import load_scene
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import Verifier


def _planner(args: argparse.Namespace, rules: RuleSet, verifier: Verifier) -> Planner:
    """The planner ``--planner`` names; with ``--feasibility`` it runs the motion gate itself
    (the rule planner on its one plan, the others inside their re-plan / repair loops)."""
    return planner_of(args, rules, verifier, commands.feasibility_callback(args) if args.feasibility else None)


def planner_of(args: argparse.Namespace, rules: RuleSet, verifier: Verifier,
               feasibility: FeasibilityCallback | None) -> Planner:
    """The planner ``--planner`` names (and its options), screening with ``feasibility`` when given,
    for ``plan`` and ``bag plan`` (agrilogic/ros/pipeline.py); built by the one planner dispatch,
    :func:`agrilogic.planners.factory.make_planner`."""
    llm = LLMOptions(**llm_options_from_args(args)) if args.planner == "llm" else None
    config = PlannerConfig(args.planner, args.confidence, alternatives=args.alternatives, llm=llm)
    return make_planner(config, rules, verifier, feasibility)


def cmd_plan(args: argparse.Namespace) -> int:
    rules = commands.rules_of(args)
    verifier = Verifier(rules)
    scene = load_scene(args.scene)
    facts = commands.facts_of(args, scene)
    result = _planner(args, rules, verifier).plan(facts)
    result = confidence.apply(confidence.ConfidenceConfig(args.confidence), rules, facts, result)
    reads = dropped_reads(verifier, scene, facts, result.plan)  # what the gates kept from this decision
    if args.json:
        extra = {"gates_dropped_read": [r.to_json() for r in reads]} if reads else {}
        commands.print_json({**result.to_json(), **extra})
    else:
        notice = notice_line(reads, facts.gates.config.k_rel, len(scene.relations))
        sys.stdout.write(plan_text(result) + (notice + "\n" if notice else ""))
    if result.outcome == OUTCOME_REOBSERVE:
        return 4
    return 0 if result.accepted else 1


def cmd_motion(args: argparse.Namespace) -> int:
    verifier = Verifier(commands.rules_of(args))
    facts = commands.facts_of(args)
    plan = commands.read_plan(args.plan_file)
    check = verifier.check(facts, plan)
    if check.plan is None:
        raise InputError(args.plan_file, "the plan fails its JSON Schema; run 'agrilogic check' for the details")
    report = gate_from_args(args).screen_plan(check.plan, facts.scene, scene_dir=Path(args.scene).resolve().parent)
    if args.json:
        commands.print_json({**report.to_json(), "verification": check.to_json()})
    else:
        text = report.to_text()
        sys.stdout.write(verdict_line(check) + "\n" + text + ("" if text.endswith("\n") else "\n"))
    return 0 if report.feasible and check.valid else 1
