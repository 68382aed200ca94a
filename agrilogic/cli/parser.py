"""The command line: ``main(argv)`` builds the parser, runs one command, maps errors to exit codes.

Exit codes: 0 success (``check``: the plan is valid), 1 the plan is invalid or
planning failed, 2 unusable input (one line on stderr, never a traceback),
3 an internal error (set AGRILOGIC_DEBUG=1 for the traceback).

Building the parser imports no handler: each sub-command names its handler with
:class:`agrilogic.cli.dispatch.Lazy`, and the handler's module is imported when it runs.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from types import ModuleType

from agrilogic import confidence
from agrilogic.cli.dispatch import Lazy
from agrilogic.cli.exit_codes import EPILOG, run_parser
from agrilogic.cli.tilt_arg import HELP as TILTS_HELP
from agrilogic.cli.tilt_arg import tool_tilts
from agrilogic.eval.campaign.cli import add_campaign_parser
from agrilogic.eval.report.cli import add_report_parser
from agrilogic.eval.results.cli import add_results_parser
from agrilogic.planners.base import PLANNER_NAMES
from agrilogic.planners.llm_options import add_llm_arguments
from agrilogic.ros.cli import add_bag_parser
from agrilogic.sim.cli import add_sim_parser
from agrilogic.solver.solve_bound import DEFAULT_SOLVE_TIMEOUT_S
from perception.cli import add_sgg_parser


def _commands() -> ModuleType:
    # loaded on dispatch, so a command pays only for its own imports
    from agrilogic.cli import commands
    return commands


def _plan_commands() -> ModuleType:
    # loaded on dispatch, so a command pays only for its own imports
    from agrilogic.cli import plan_commands
    return plan_commands


def _common(p: argparse.ArgumentParser, plan_input: bool = False, scene: bool = True) -> None:
    if scene:
        p.add_argument("scene", help="scene graph JSON file (see 'agrilogic schema scene')")
    if plan_input:
        p.add_argument("plan_file", metavar="PLAN", help="plan JSON file, or - for standard input")
    add_rules_arguments(p)
    p.add_argument("-c", "--const", action="append", default=[], metavar="NAME=VALUE",
                   help="override a #const of the rules, e.g. -c delta_leaf=4 (repeatable); the name "
                        "must be a #const of the rules and the value of its default's kind (a 32-bit "
                        "integer or a lower-case symbol), else exit 2")
    p.add_argument("--tau-det", type=float, default=0.05, metavar="S",
                   help="admission gate: drop objects with score below S (default 0.05)")
    p.add_argument("--k-rel", type=int, default=None, metavar="K",
                   help="admission gate: keep the top K relations by s_i*s_j*s_rel, ties to the "
                        "predicate first in the ontology (occluded, attached_to, near, in_front_of), then "
                        "the lower ids (default 100; a scene marked \"ground_truth\": true, as a sim "
                        "bundle's scene.json, keeps every relation)")
    p.add_argument("--solve-timeout", type=float, default=DEFAULT_SOLVE_TIMEOUT_S, metavar="S",
                   help="wall-clock bound on each clingo grounding and each solve [s] (default "
                        f"{DEFAULT_SOLVE_TIMEOUT_S:g}); past it the command stops with exit 2, naming the "
                        "program part (rules, -c constants or a scene too large to ground)")


RULES_HELP = ("extra .lp rules (repeatable): each .lp file (a folder: every .lp file under it) is ADDED to the "
              "checks, whatever its name; a file named like a packaged one (e.g. show.lp) is refused, "
              "exit 2 (see --replace-rules)")
REPLACE_HELP = ("replace the packaged rules file NAME (as 'agrilogic rules --loaded' lists it, e.g. "
                "verify/show.lp) by FILE, in every program it belongs to (repeatable); one notice line on "
                "stderr per replaced file")


def add_rules_arguments(p: argparse.ArgumentParser) -> None:
    """``--rules`` (added files) and ``--replace-rules NAME=FILE`` (an explicit replacement)."""
    p.add_argument("--rules", action="append", default=[], metavar="DIR_OR_FILE", help=RULES_HELP)
    p.add_argument("--replace-rules", action="append", default=[], metavar="NAME=FILE", help=REPLACE_HELP)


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


def _motion_options(p: argparse.ArgumentParser, gate_only: bool = False) -> None:
    if not gate_only:
        p.add_argument("--feasibility", action="store_true",
                       help="screen every primitive with the motion layer (IK, collision, OMPL); "
                            "infeasible steps become 'feasibility' violations (needs the 'motion' extra)")
    p.add_argument("--robot", metavar="PATH",
                   help="robot URDF (default: $AGRILOGIC_ROBOT, then robot_descriptions' rby1, then the "
                        "embedded dual 7-DoF model)")
    p.add_argument("--motion-seed", type=int, default=0, help="seed of the IK restarts and OMPL (default 0)")
    p.add_argument("--tool-tilts", type=tool_tilts, default=None, metavar="DEG[,DEG]", help=TILTS_HELP)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="agrilogic",
        description="Auditable planning for dual-arm greenhouse robots: scene graph -> FACTs -> "
                    "plan -> clingo verification and explanation.",
        epilog=EPILOG,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("facts", help="print the closed FACT set of a scene",
                       description="Admit the scene through the gates and print its FACTs (Eq. 19). "
                                   "Same input, byte-identical output.", epilog=EPILOG)
    _common(p)
    p.add_argument("--format", choices=("asp", "text", "json"), default="asp",
                   help="asp: ASP atoms (default); text: the compact prompt serialisation; json")
    p.set_defaults(func=Lazy(_commands, "cmd_facts"))

    p = sub.add_parser("plan", help="plan on a scene and verify the plan",
                       description="Run a planner on the scene's FACTs; the plan is always verified.",
                       epilog=EPILOG)
    _common(p)
    p.add_argument("--planner", choices=PLANNER_NAMES, default="rules",
                   help="rules: Algorithm 1 (default)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    add_planner_arguments(p)
    _motion_options(p)
    p.set_defaults(func=Lazy(_plan_commands, "cmd_plan"))

    p = sub.add_parser("check", help="verify a plan against a scene",
                       description="Schema, FACT consistency, preconditions and action order. "
                                   "Exit 0 valid, 1 invalid, 2 unusable input.", epilog=EPILOG)
    _common(p, plan_input=True)
    p.add_argument("--json", action="store_true", help="print the verdict as JSON")
    _motion_options(p)
    p.set_defaults(func=Lazy(_commands, "cmd_check"))

    p = sub.add_parser("explain", help="explain why a plan is valid or not",
                       description="Each violation with its rule text and location, and the FACT that "
                                   "triggered it or is missing; the supporting FACTs when valid.",
                       epilog=EPILOG)
    _common(p, plan_input=True)
    p.add_argument("--json", action="store_true", help="print the explanation as JSON")
    p.add_argument("--minimal", action="store_true",
                   help="the smallest set of the plan's claims that cannot hold together (minimal "
                        "unsatisfiable core over clingo assumptions), with the checks that rule it out")
    p.add_argument("--fix", action="store_true",
                   help="the nearest valid plan (smallest weighted edit: task > target > cooperation > "
                        "action > evidence), as a diff")
    p.set_defaults(func=Lazy(_commands, "cmd_explain"))

    p = sub.add_parser("why", help="why the planners do not choose a decision",
                       description="Which rule, planner exclusion, motion-gate verdict (--feasibility) or "
                                   "preference rules out a task/target, with the warrant conditions checked "
                                   "and this scene's counts.",
                       epilog=EPILOG)
    _common(p)
    p.add_argument("--task", required=True, help="harvest, prune, thin or idle")
    p.add_argument("--target", type=int, default=None, help="target object id (omit for idle)")
    p.add_argument("--json", action="store_true", help="print as JSON")
    _motion_options(p)
    p.set_defaults(func=Lazy(_commands, "cmd_why"))

    p = sub.add_parser("motion", help="screen a plan's primitives geometrically (Eqs. 24-29)",
                       description="Goals, joint solutions, path lengths, timings and feasibility "
                                   "violations for each primitive of a plan. Exit 0 feasible and valid, "
                                   "1 otherwise.", epilog=EPILOG)
    _common(p, plan_input=True)
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    _motion_options(p, gate_only=True)
    p.set_defaults(func=Lazy(_plan_commands, "cmd_motion"))

    p = sub.add_parser("rules", help="list every check of the verifier, or the rule files in force",
                       description="Every violation code with category, severity and rule location; with "
                                   "--loaded, every rule file in force instead: packaged, user (--rules: "
                                   "added) and replacement (--replace-rules: which packaged file it "
                                   "replaces). A --rules file never replaces a packaged one by its name: one "
                                   "named like a packaged file is refused (exit 2); replacing one takes "
                                   "--replace-rules NAME=FILE.", epilog=EPILOG)
    add_rules_arguments(p)
    p.add_argument("--loaded", action="store_true",
                   help="list the rule files in force (origin, file, what it replaces) instead of the checks")
    p.add_argument("--json", action="store_true", help="print as JSON")
    p.set_defaults(func=Lazy(_commands, "cmd_rules"))

    p = sub.add_parser("schema", help="print a JSON Schema (plan or scene)",
                       description="Print the published JSON Schema of a plan or a scene.")
    p.add_argument("which", choices=("plan", "scene"))
    p.set_defaults(func=Lazy(_commands, "cmd_schema"))

    add_extension_parsers(sub)
    add_results_parser(sub)
    return parser


def add_plan_options(p: argparse.ArgumentParser) -> None:
    """Every option of ``plan`` but its SCENE and --planner: rules, gates, planners, motion (``bag plan``)."""
    _common(p, scene=False)
    add_planner_arguments(p)
    _motion_options(p)


def add_extension_parsers(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Commands contributed by later stages: the evaluation report and campaign, scene-graph
    generation and the simulation (their handlers, and the optional extras torch and mujoco,
    load when one of them runs)."""
    add_report_parser(sub)
    add_campaign_parser(sub)
    add_sgg_parser(sub)
    add_sim_parser(sub)
    add_bag_parser(sub, add_plan_options)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command; returns the exit code (never raises for bad input).

    The error-to-exit-code mapping is :func:`agrilogic.cli.exit_codes.run_command`, shared with
    ``perception.cli``.
    """
    return run_parser(build_parser(), argv)
