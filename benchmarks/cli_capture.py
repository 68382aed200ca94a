"""Capture the CLI's surface of one source tree into one text file: every ``--help``, a set of usage
errors and a few example commands, each with its exit code, stdout and stderr, byte for byte.

Issue #30 asks that "every CLI --help, usage error and exit code" be byte-identical before and after;
capture both trees and ``diff`` the two files. The command tree is walked in the tree under test
(its ``agrilogic.cli.build_parser``, or ``--parser MODULE:FUNCTION``): every (sub)command gets
``--help`` and an unknown option; a command with required arguments is also run without them, one
with subcommands with an unknown one, and every option with ``choices`` with a value outside them.
All of these fail in argparse, before any handler runs. Then :data:`EXAMPLES` (the README's
examples/ files, a few handler-level errors) run in a scratch folder whose ``examples`` links to the
tree's, so paths print the same for both trees.

Run:  .venv/bin/python benchmarks/cli_capture.py --tree TREE --out FILE [--parser MODULE:FUNCTION]
      e.g. git worktree add --detach ../before <commit>; capture --tree ../before and --tree . ; diff the files
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import subprocess
import sys
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

from tree_env import check_tree, tree_env, write_boot  # benchmarks/tree_env.py

#: A value no option's ``choices`` and no command name holds.
BAD = "__no_such_value__"

#: Commands beyond the argparse walk (run in a scratch folder with ``examples`` -> the tree's examples/).
EXAMPLES: tuple[tuple[str, ...], ...] = (
    ("check", "examples/fig4_leaf_occlusion.json", "examples/fig4_leaf_occlusion.plan.json"),
    ("check", "examples/fig4_leaf_occlusion.json", "examples/fig4_hallucinated.plan.json", "--json"),
    ("check", "examples/no_such_scene.json", "examples/fig4_leaf_occlusion.plan.json"),
    ("check", "examples/fig4_leaf_occlusion.json", "examples/fig4_leaf_occlusion.plan.json", "-c", "no_such=1"),
    ("facts", "examples/fig4_leaf_occlusion.json"),
    ("plan", "examples/fig4_leaf_occlusion.json", "--json"),
    ("plan", "examples/fig4_leaf_occlusion.json", "--planner", "asp"),
    ("explain", "examples/fig4_leaf_occlusion.json", "examples/fig4_hallucinated.plan.json"),
    ("why", "examples/fig4_leaf_occlusion.json", "--task", "harvest", "--target", "999"),
    ("rules",),
    ("rules", "--loaded"),
    ("campaign", "--trials", "-1", "--out", "scratch_run"),
    ("campaign", "--planner", BAD, "--out", "scratch_run"),
)


def subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """A parser's subcommands by name (aliases included), in declaration order."""
    out: dict[str, argparse.ArgumentParser] = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            out.update(action.choices)
    return out


def walk(parser: argparse.ArgumentParser, path: tuple[str, ...] = ()
         ) -> Iterator[tuple[tuple[str, ...], argparse.ArgumentParser]]:
    """Every (sub)command path with its parser, depth first, the root ``()`` first."""
    yield path, parser
    for name, sub in subcommands(parser).items():
        yield from walk(sub, (*path, name))


def _required(action: argparse.Action) -> bool:
    if isinstance(action, argparse._SubParsersAction):
        return bool(action.required)
    if not action.option_strings:
        return action.nargs not in ("?", "*", argparse.SUPPRESS)
    return bool(action.required)


def probes(parser: argparse.ArgumentParser) -> list[list[str]]:
    """The argument lists to capture: for each command path ``--help`` and an unknown option; the path
    alone when it has required arguments; an unknown subcommand; each ``choices`` option with :data:`BAD`."""
    out: list[list[str]] = []
    for path, p in walk(parser):
        out.append([*path, "--help"])
        out.append([*path, "--no-such-option"])
        if any(_required(a) for a in p._actions):
            out.append(list(path))
        if subcommands(p):
            out.append([*path, BAD])
        for a in p._actions:
            if a.option_strings and a.choices is not None and not isinstance(a, argparse._SubParsersAction):
                out.append([*path, a.option_strings[-1], BAD])
    return out


def load_parser(spec: str) -> argparse.ArgumentParser:
    """``MODULE:FUNCTION`` -> the parser that function builds."""
    module, _, func = spec.partition(":")
    parser = getattr(importlib.import_module(module), func)()
    if not isinstance(parser, argparse.ArgumentParser):
        raise TypeError(f"{spec} returned {type(parser).__name__}, not an ArgumentParser")
    return parser


def block(argv: Sequence[str], returncode: int, stdout: bytes, stderr: bytes) -> str:
    """One captured command as text (undecodable bytes shown as backslash escapes)."""
    def text(b: bytes) -> str:
        return b.decode("utf-8", "backslashreplace")
    return (f"$ agrilogic {' '.join(argv)}\n[exit {returncode}]\n--- stdout\n{text(stdout)}"
            f"\n--- stderr\n{text(stderr)}\n=== end\n")


def capture(python: str, tree: Path, parser_spec: str, timeout_s: float = 120.0) -> str:
    """Every probe and example of ``tree``, as one text (see :func:`block`)."""
    with tempfile.TemporaryDirectory(prefix="cli_capture_") as tmp:
        scratch = Path(tmp) / "cwd"
        scratch.mkdir()
        (scratch / "examples").symlink_to((tree / "examples").resolve())
        env = tree_env(tree, write_boot(Path(tmp) / "boot"))
        env["COLUMNS"] = "80"
        env.pop("AGRILOGIC_ROBOT", None)
        check_tree(python, tree, env, scratch)
        listed = subprocess.run([python, str(Path(__file__).resolve()), "--list", parser_spec], env=env,
                                cwd=scratch, capture_output=True, text=True, timeout=timeout_s, check=False)
        if listed.returncode != 0:
            raise RuntimeError(f"walking {parser_spec} in {tree} failed: {listed.stderr.strip()[-500:]}")
        argvs: list[list[str]] = json.loads(listed.stdout) + [list(e) for e in EXAMPLES]
        parts = [f"# CLI capture: {len(argvs)} commands ({parser_spec})\n"]
        for argv in argvs:
            proc = subprocess.run([python, "-m", "agrilogic", *argv], env=env, cwd=scratch,
                                  capture_output=True, timeout=timeout_s, check=False)
            parts.append(block(argv, proc.returncode, proc.stdout, proc.stderr))
        return "".join(parts)


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="cli_capture.py", description=__doc__.splitlines()[0])
    ap.add_argument("--tree", type=Path, default=Path("."), help="source tree (default: the current folder)")
    ap.add_argument("--out", type=Path, help="text file to write (default: standard output)")
    ap.add_argument("--parser", default="agrilogic.cli:build_parser", metavar="MODULE:FUNCTION",
                    help="the function building the CLI's parser (default agrilogic.cli:build_parser)")
    ap.add_argument("--python", default=sys.executable, help="interpreter (default: this one)")
    ap.add_argument("--list", metavar="MODULE:FUNCTION", help=argparse.SUPPRESS)  # internal: run in the tree
    args = ap.parse_args(argv)
    if args.list:
        print(json.dumps(probes(load_parser(args.list))))
        return 0
    text = capture(args.python, args.tree, args.parser)
    if args.out is None:
        sys.stdout.write(text)
    else:
        args.out.write_text(text, encoding="utf-8")
        print(f"{text.count('=== end')} commands -> {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    os.environ.setdefault("MUJOCO_GL", "egl")
    sys.exit(main())
