"""The handlers behind each CLI command. Each returns an exit code; errors are typed."""

from __future__ import annotations

import argparse
import json
import sys
from importlib import resources
from pathlib import Path
from typing import Any

from agrilogic import confidence, jsonio
from agrilogic.diagnose import Diagnoser
from agrilogic.errors import InputError
from agrilogic.eval.campaign.cli import add_campaign_parser
from agrilogic.eval.report.cli import add_report_parser
from agrilogic.explain import explain
from agrilogic.facts import FactSet, build_facts
from agrilogic.gates import GateConfig
from agrilogic.plan_text import core_text, fix_text, plan_text, verdict_line
from agrilogic.planners.asp import AspPlanner
from agrilogic.planners.base import OUTCOME_REOBSERVE, FeasibilityCallback, Planner
from agrilogic.planners.llm import LLMPlanner
from agrilogic.planners.llm.cli_args import add_llm_arguments, llm_options_from_args
from agrilogic.planners.rules import RulePlanner
from agrilogic.ruleset import RuleSet
from agrilogic.scene import load_scene, read_json
from agrilogic.sim.cli import add_sim_parser
from agrilogic.solve_bound import DEFAULT_SOLVE_TIMEOUT_S
from agrilogic.verify import Verifier
from agrilogic.why import why
from motion.feasibility import FeasibilityGate
from perception.cli import add_sgg_parser

PLANNERS = ("rules", "asp", "llm")


def _print_json(value: Any) -> None:
    sys.stdout.write(json.dumps(value, indent=2, sort_keys=False) + "\n")


def _facts(args: argparse.Namespace) -> FactSet:
    gates = GateConfig(tau_det=args.tau_det, k_rel=args.k_rel)
    return build_facts(load_scene(args.scene), gates)


def _rules(args: argparse.Namespace) -> RuleSet:
    return RuleSet.load(args.rules, getattr(args, "const", []) or [],
                        getattr(args, "solve_timeout", DEFAULT_SOLVE_TIMEOUT_S))


def _read_plan(path: str) -> Any:
    if path == "-":
        stream = getattr(sys.stdin, "buffer", None)
        try:
            data: str | bytes = stream.read() if stream is not None else sys.stdin.read()
        except UnicodeDecodeError as exc:
            raise InputError("<stdin>", f"not UTF-8 text ({exc.reason})") from None
        return jsonio.loads(data, "<stdin>")
    return read_json(path, "plan")


def cmd_facts(args: argparse.Namespace) -> int:
    facts = _facts(args)
    if args.format == "json":
        _print_json(facts.to_json())
    elif args.format == "text":
        sys.stdout.write(facts.to_text())
    else:
        sys.stdout.write(facts.to_asp())
        for d in facts.gates.dropped:
            sys.stdout.write(f"% gate dropped {d.kind} {tuple(d.item)}: {d.reason}\n")
    if args.format != "asp" and facts.gates.dropped:
        print(f"agrilogic: gates dropped {len(facts.gates.dropped)} item(s) "
              f"(see --format json)", file=sys.stderr)
    return 0


def add_planner_arguments(p: argparse.ArgumentParser) -> None:
    """Options of the non-baseline planners (each group only matters for its planner)."""
    p.add_argument("--confidence", choices=confidence.MODES, default="off",
                   help="confidence-aware FACTs (off by default): reobserve = a decision resting on an "
                        "occluded relation scored below the band (-c confidence_band=500, permille) "
                        "returns re-observe (exit 4); conservative = the asp planner avoids such "
                        "decisions first")
    g = p.add_argument_group("asp planner")
    g.add_argument("--alternatives", type=int, default=0, metavar="N",
                   help="also report the N next-best valid plans the solver rejected")
    add_llm_arguments(p.add_argument_group("llm planner"))


def _planner(args: argparse.Namespace, rules: RuleSet, verifier: Verifier) -> Planner:
    """The planner ``--planner`` names; with ``--feasibility`` it runs the motion gate itself
    (the rule planner on its one plan, the others inside their re-plan / repair loops)."""
    feasibility = _feasibility_callback(args) if args.feasibility else None
    if args.planner == "rules":
        if args.confidence == "conservative":
            raise InputError("--confidence", "conservative planning needs --planner asp "
                             "(Algorithm 1 is fixed); use reobserve with the rule planner")
        return RulePlanner(rules, verifier, feasibility=feasibility)
    if args.planner == "asp":
        group = "planner_conservative" if args.confidence == "conservative" else "planner"
        return AspPlanner(rules, verifier, alternatives=args.alternatives, group=group, feasibility=feasibility)
    return LLMPlanner(verifier=verifier, feasibility=feasibility, **llm_options_from_args(args))


def cmd_plan(args: argparse.Namespace) -> int:
    rules = _rules(args)
    verifier = Verifier(rules)
    facts = _facts(args)
    result = _planner(args, rules, verifier).plan(facts)
    result = confidence.apply(confidence.ConfidenceConfig(args.confidence), rules, facts, result)
    if args.json:
        _print_json(result.to_json())
    else:
        sys.stdout.write(plan_text(result))
    if result.outcome == OUTCOME_REOBSERVE:
        return 4
    return 0 if result.accepted else 1


#: The motion layer's seeds feed OMPL's unsigned 32-bit RNG seed.
SEED_MAX = 2**32 - 1


def _gate(args: argparse.Namespace) -> FeasibilityGate:
    if not 0 <= args.motion_seed <= SEED_MAX:
        raise InputError("--motion-seed", f"must be an integer in [0, {SEED_MAX}], got {args.motion_seed}")
    return FeasibilityGate.create(robot=args.robot, seed=args.motion_seed)


def _feasibility_callback(args: argparse.Namespace) -> FeasibilityCallback:
    """The motion gate as a (plan, scene) -> violations callback, depth images resolved beside the scene."""
    return _gate(args).as_callback(scene_dir=Path(args.scene).resolve().parent)


def cmd_check(args: argparse.Namespace) -> int:
    verifier = Verifier(_rules(args))
    facts = _facts(args)
    plan = _read_plan(args.plan_file)
    result = verifier.check(facts, plan)
    if args.feasibility and result.valid and result.plan is not None:
        result = verifier.merged(result, _feasibility_callback(args)(result.plan, facts.scene))
    if args.json:
        _print_json(result.to_json())
    else:
        lines = [verdict_line(result)]
        for v in result.violations:
            lines.append(f"  [{v.severity}] {v.category}/{v.code}: {v.message}  ({v.rule})")
        sys.stdout.write("\n".join(lines) + "\n")
    return 0 if result.valid else 1


def cmd_explain(args: argparse.Namespace) -> int:
    rules = _rules(args)
    verifier = Verifier(rules)
    facts = _facts(args)
    plan = _read_plan(args.plan_file)
    explanation = explain(verifier, facts, plan)
    deep = args.minimal or args.fix
    out: dict[str, Any] = explanation.to_json() if args.json and not deep else {}
    text = [explanation.to_text()]
    if args.minimal or args.fix:
        diag = Diagnoser(rules)
        typed = explanation.result.plan
        if args.minimal:
            core = diag.minimal_core(facts, typed) if typed is not None else None
            part = core.to_json() if core else {"core": [], "atoms": [], "violations": []}
            out.update(part if not args.fix else {"minimal": part})
            text.append(core_text(core, typed is None))
        if args.fix:
            fix = diag.nearest_fix(facts, typed) if typed is not None else None
            if fix is None:
                fix_json: dict[str, Any] = {"fix": None, "cost": None, "diff": []}
            else:
                fix_json = fix
            out.update(fix_json)
            text.append(fix_text(fix))
    if args.json:
        _print_json(out)
    else:
        sys.stdout.write("\n".join(text))
    return 0 if explanation.result.valid else 1


def cmd_why(args: argparse.Namespace) -> int:
    answer = why(Diagnoser(_rules(args)), _facts(args), args.task, args.target)
    if args.json:
        _print_json(answer.to_json())
    else:
        sys.stdout.write(answer.to_text())
    return 0


def cmd_motion(args: argparse.Namespace) -> int:
    verifier = Verifier(_rules(args))
    facts = _facts(args)
    plan = _read_plan(args.plan_file)
    check = verifier.check(facts, plan)
    if check.plan is None:
        raise InputError(args.plan_file, "the plan fails its JSON Schema; run 'agrilogic check' for the details")
    report = _gate(args).screen_plan(check.plan, facts.scene, scene_dir=Path(args.scene).resolve().parent)
    if args.json:
        _print_json({**report.to_json(), "verification": check.to_json()})
    else:
        text = report.to_text()
        sys.stdout.write(verdict_line(check) + "\n" + text + ("" if text.endswith("\n") else "\n"))
    return 0 if report.feasible and check.valid else 1


def cmd_rules(args: argparse.Namespace) -> int:
    checks = RuleSet.load(args.rules).checks("verify")
    rows = sorted(checks.values(), key=lambda c: (c.category, c.code))
    if args.json:
        _print_json([{"code": c.code, "category": c.category, "severity": c.severity,
                      "message": c.template, "rules": list(c.locations)} for c in rows])
        return 0
    for c in rows:
        sys.stdout.write(f"{c.category:<13}{c.severity:<8}{c.code:<30}{', '.join(c.locations)}\n")
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    path = resources.files("agrilogic").joinpath("schemas", f"{args.which}.schema.json")
    sys.stdout.write(path.read_text(encoding="utf-8"))
    return 0


def add_extension_parsers(sub: Any) -> None:
    """Commands contributed by later stages: the evaluation report and campaign, scene-graph
    generation and the simulation (their optional extras, torch and mujoco, load when used)."""
    add_report_parser(sub)
    add_campaign_parser(sub)
    add_sgg_parser(sub)
    add_sim_parser(sub)
