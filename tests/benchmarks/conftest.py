"""A fake source tree for the benchmark harness tests: a tiny ``agrilogic`` with a CLI, a
``package-dir`` data package (``agrilogic.asp`` -> ``asp/``, as in the project) and empty ``motion``
and ``perception`` packages, so no test has to copy the project."""

from __future__ import annotations

from pathlib import Path

import pytest

CLI = '''
import argparse
import sys


def build_parser():
    parser = argparse.ArgumentParser(prog="agrilogic")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    p = sub.add_parser("hello", help="say hello")
    p.add_argument("name")
    p.add_argument("--tone", choices=("warm", "cold"), default="warm")
    g = sub.add_parser("group", help="a command with subcommands")
    gs = g.add_subparsers(dest="sub")
    gs.add_parser("leaf", help="a nested command").add_argument("--n", type=int, default=1)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    if args.command == "hello":
        print(f"hello {args.name}")
        return 0
    return 3
'''


@pytest.fixture
def fake_tree(tmp_path: Path) -> Path:
    tree = tmp_path / "tree"
    for pkg in ("agrilogic", "motion", "perception", "asp"):
        (tree / pkg).mkdir(parents=True)
        (tree / pkg / "__init__.py").write_text("")
    (tree / "agrilogic" / "cli.py").write_text(CLI)
    (tree / "agrilogic" / "__main__.py").write_text("import sys\nfrom agrilogic.cli import main\nsys.exit(main())\n")
    (tree / "asp" / "rules.lp").write_text("% fake\n")
    (tree / "examples").mkdir()
    (tree / "pyproject.toml").write_text('[tool.setuptools]\npackage-dir = { "agrilogic.asp" = "asp" }\n')
    return tree
