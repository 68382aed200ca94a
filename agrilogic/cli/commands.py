"""The handlers of the verifier's commands (facts, check, explain, why, rules, schema) and how
every core command reads its inputs. Each handler returns an exit code; errors are typed.

Their parsers are built in :mod:`agrilogic.cli`, which imports this module only when one of
these commands runs; ``plan`` and ``motion`` are :mod:`agrilogic.cli.plan_commands`.
"""

from __future__ import annotations

import argparse
import json
import sys
from importlib import resources

from agrilogic import jsonio
from agrilogic.cli.plan_text import core_text, fix_text, verdict_line
from agrilogic.diagnose import Diagnoser
from agrilogic.errors import InputError
from agrilogic.explain import explain
from agrilogic.facts import FactSet, build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.jsonio import JsonObject
from agrilogic.planners.base import FeasibilityCallback
from agrilogic.scene import Scene, load_scene, read_json
from agrilogic.solver.ruleset import RuleSet
from agrilogic.solver.solve_bound import DEFAULT_SOLVE_TIMEOUT_S
from agrilogic.verify import Verifier
from agrilogic.why import why


def print_json(value: object) -> None:
    sys.stdout.write(json.dumps(value, indent=2, sort_keys=False) + "\n")


def facts_of(args: argparse.Namespace, scene: Scene | None = None) -> FactSet:
    """The FACTs of ``args.scene`` (or of ``scene``, already loaded from it) through the gates of
    ``--tau-det`` / ``--k-rel`` (a ground-truth scene keeps every relation unless --k-rel is given)."""
    scene = scene if scene is not None else load_scene(args.scene)
    return build_facts(scene, AdmissionConfig.for_scene(scene, args.tau_det, args.k_rel))


def rules_of(args: argparse.Namespace) -> RuleSet:
    """The rules a command runs: ``--rules``, ``--replace-rules``, ``-c``, ``--solve-timeout``; one
    notice line on stderr for each packaged file a ``--replace-rules`` file replaces."""
    rules = RuleSet.load(args.rules, getattr(args, "const", []) or [],
                         getattr(args, "solve_timeout", DEFAULT_SOLVE_TIMEOUT_S),
                         getattr(args, "replace_rules", []) or [])
    for f in rules.files:
        if f.replaces is not None:
            sys.stderr.write(f"agrilogic: notice: {f.replaces} is replaced by {f.display} (--replace-rules)\n")
    return rules


def read_plan(path: str) -> object:
    """The plan file (``-``: standard input) as parsed JSON, any value: the verifier checks its schema."""
    if path == "-":
        stream = getattr(sys.stdin, "buffer", None)
        try:  # at most jsonio.MAX_INPUT_BYTES: an endless pipe is refused, not read until memory runs out
            data: str | bytes = (jsonio.read_capped(stream, "<stdin>") if stream is not None
                                 else sys.stdin.read(jsonio.MAX_INPUT_BYTES + 1))
        except UnicodeDecodeError as exc:
            raise InputError("<stdin>", f"not UTF-8 text ({exc.reason})") from None
        if len(data) > jsonio.MAX_INPUT_BYTES:
            raise InputError("<stdin>", f"more than {jsonio.MAX_INPUT_BYTES // 2**20} MiB (the bound on one input)")
        return jsonio.loads(data, "<stdin>")
    return read_json(path, "plan")


def cmd_facts(args: argparse.Namespace) -> int:
    facts = facts_of(args)
    if args.format == "json":
        print_json(facts.to_json())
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


def feasibility_callback(args: argparse.Namespace) -> FeasibilityCallback:
    """The motion gate of ``--feasibility`` as a (plan, scene) -> violations callback."""
    # the motion layer (numpy, the robot) loads under --feasibility only: a plain check pays for the verifier
    from agrilogic.cli.gate_args import feasibility_callback as from_args

    return from_args(args)


def cmd_check(args: argparse.Namespace) -> int:
    verifier = Verifier(rules_of(args))
    facts = facts_of(args)
    plan = read_plan(args.plan_file)
    result = verifier.check(facts, plan)
    if args.feasibility and result.valid and result.plan is not None:
        result = verifier.merged(result, feasibility_callback(args)(result.plan, facts.scene))
    if args.json:
        print_json(result.to_json())
    else:
        lines = [verdict_line(result)]
        for v in result.violations:
            lines.append(f"  [{v.severity}] {v.category}/{v.code}: {v.message}  ({v.rule})")
        sys.stdout.write("\n".join(lines) + "\n")
    return 0 if result.valid else 1


def cmd_explain(args: argparse.Namespace) -> int:
    rules = rules_of(args)
    verifier = Verifier(rules)
    facts = facts_of(args)
    plan = read_plan(args.plan_file)
    explanation = explain(verifier, facts, plan)
    deep = args.minimal or args.fix
    out: JsonObject = explanation.to_json() if args.json and not deep else {}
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
                fix_json: JsonObject = {"fix": None, "cost": None, "diff": []}
            else:
                fix_json = fix
            out.update(fix_json)
            text.append(fix_text(fix))
    if args.json:
        print_json(out)
    else:
        sys.stdout.write("\n".join(text))
    return 0 if explanation.result.valid else 1


def cmd_why(args: argparse.Namespace) -> int:
    diag = Diagnoser(rules_of(args))
    facts = facts_of(args)
    answer = why(diag, facts, args.task, args.target, feasibility_callback(args) if args.feasibility else None)
    if args.json:
        print_json(answer.to_json())
    else:
        sys.stdout.write(answer.to_text())
    return 0


def cmd_rules(args: argparse.Namespace) -> int:
    rules = rules_of(args)
    if args.loaded:
        return _loaded(rules, args.json)
    checks = rules.checks("verify")
    rows = sorted(checks.values(), key=lambda c: (c.category, c.code))
    if args.json:
        print_json([{"code": c.code, "category": c.category, "severity": c.severity,
                      "message": c.template, "rules": list(c.locations)} for c in rows])
        return 0
    for c in rows:
        sys.stdout.write(f"{c.category:<13}{c.severity:<8}{c.code:<30}{', '.join(c.locations)}\n")
    return 0


def _loaded(rules: RuleSet, as_json: bool) -> int:
    """``rules --loaded``: every rule file in force, with its origin and what it replaces."""
    in_order = sorted(rules.files, key=lambda f: (f.origin == "user", f.name))  # the user's added files last
    rows = [{"file": f.display, "origin": f.origin, "replaces": f.replaces,
             "programs": [g for g, names in rules.groups.items() if f.name in names]} for f in in_order]
    if as_json:
        print_json(rows)
        return 0
    for row in rows:
        replaces = f"  (replaces {row['replaces']})" if row["replaces"] else ""
        sys.stdout.write(f"{row['origin']:<13}{row['file']}{replaces}\n")
    return 0


def cmd_schema(args: argparse.Namespace) -> int:
    path = resources.files("agrilogic").joinpath("schemas", f"{args.which}.schema.json")
    sys.stdout.write(path.read_text(encoding="utf-8"))
    return 0
