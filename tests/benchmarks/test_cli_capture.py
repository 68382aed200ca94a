"""benchmarks/cli_capture.py: the CLI's --help texts, usage errors and exit codes of one tree, as text."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import cli_capture as cc  # noqa: E402

from agrilogic.cli import build_parser  # noqa: E402


def _parser() -> argparse.ArgumentParser:
    root = argparse.ArgumentParser(prog="x")
    sub = root.add_subparsers(dest="c", required=True)
    a = sub.add_parser("a")
    a.add_argument("scene")
    a.add_argument("--mode", choices=("m1", "m2"))
    b = sub.add_parser("b")
    b.add_argument("--opt", nargs="?")
    bs = b.add_subparsers(dest="d")
    bs.add_parser("deep").add_argument("--k", required=True)
    return root


def test_walk_reaches_nested_subcommands() -> None:
    assert [path for path, _ in cc.walk(_parser())] == [(), ("a",), ("b",), ("b", "deep")]


def test_probes_cover_help_errors_required_and_choices() -> None:
    got = cc.probes(_parser())
    for path in ([], ["a"], ["b"], ["b", "deep"]):
        assert [*path, "--help"] in got
        assert [*path, "--no-such-option"] in got
    assert [] in got and ["a"] in got and ["b", "deep"] in got  # required arguments missing
    assert ["b"] not in got  # nothing required: it would run
    assert [cc.BAD] in got and ["b", cc.BAD] in got
    assert ["a", "--mode", cc.BAD] in got


def test_the_projects_cli_is_walked_to_its_leaves() -> None:
    paths = {path for path, _ in cc.walk(build_parser())}
    assert {("check",), ("plan",), ("campaign",), ("campaign", "sweep"), ("sim", "run"), ("bag", "plan")} <= paths
    probes = cc.probes(build_parser())
    assert ["campaign", "replay", "--help"] in probes
    assert ["plan", "--planner", cc.BAD] in probes


def test_capture_runs_each_probe_in_the_tree(fake_tree: Path) -> None:
    text = cc.capture(sys.executable, fake_tree, "agrilogic.cli:build_parser")
    blocks = text.split("=== end\n")
    assert text.startswith("# CLI capture: ")
    hello = next(b for b in blocks if b.startswith("$ agrilogic hello --help\n"))
    assert hello.startswith("$ agrilogic hello --help\n[exit 0]\n--- stdout\nusage: agrilogic hello [-h]")
    bad = next(b for b in blocks if b.startswith("$ agrilogic hello --tone __no_such_value__\n"))
    assert "[exit 2]" in bad and "invalid choice: '__no_such_value__'" in bad
    assert any(b.startswith("$ agrilogic group leaf --help\n[exit 0]") for b in blocks)
    assert text == cc.capture(sys.executable, fake_tree, "agrilogic.cli:build_parser")  # byte-stable


def test_block_keeps_undecodable_bytes_visible() -> None:
    assert cc.block(["x"], 2, b"", b"\xff\n") == "$ agrilogic x\n[exit 2]\n--- stdout\n\n--- stderr\n\\xff\n\n=== end\n"
