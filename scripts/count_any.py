"""Count the uses of ``typing.Any`` in the production code, per package.

A use is the name ``Any`` (or ``typing.Any``) anywhere in the code: annotations, aliases,
``cast`` targets, quoted annotations. ``from typing import Any`` itself is not a use, and
neither is the word in a docstring or a comment. tests/scripts/test_count_any.py bounds the
counts of ``agrilogic/eval`` and the other packages, so a new ``Any`` has to be argued for.

Run:  python scripts/count_any.py [ROOT]   (one line per package folder, then the totals)
"""

from __future__ import annotations

import ast
import sys
from collections import Counter
from pathlib import Path

#: The production packages (the tests, benchmarks and scripts are not counted).
PACKAGES = ("agrilogic", "motion", "perception")


def _annotation_strings(tree: ast.AST) -> list[str]:
    """The quoted annotations and ``cast`` targets of a module (``x: "dict[str, Any]"``), which ``ast``
    keeps as strings."""
    found: list[ast.expr | None] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.AnnAssign | ast.arg):
            found.append(node.annotation)
        elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            found.append(node.returns)
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "cast" \
                and node.args:
            found.append(node.args[0])
    return [n.value for n in found if isinstance(n, ast.Constant) and isinstance(n.value, str)]


def _is_any(node: ast.AST) -> bool:
    """``Any`` or ``typing.Any``."""
    if isinstance(node, ast.Name):
        return node.id == "Any"
    return isinstance(node, ast.Attribute) and node.attr == "Any" and isinstance(node.value, ast.Name) \
        and node.value.id == "typing"


def count_source(source: str) -> int:
    """The uses of ``Any`` in one module's source."""
    tree = ast.parse(source)
    n = sum(1 for node in ast.walk(tree) if _is_any(node))
    for text in _annotation_strings(tree):
        try:
            n += count_source(text)
        except SyntaxError:
            continue
    return n


def count_tree(root: Path) -> Counter[str]:
    """Uses per package folder (``agrilogic/eval/report``: its own modules, not its subfolders)."""
    counts: Counter[str] = Counter()
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            counts[path.parent.relative_to(root).as_posix()] += count_source(path.read_text(encoding="utf-8"))
    return counts


def total(counts: Counter[str], prefix: str) -> int:
    """Uses in the folder ``prefix`` and everything under it."""
    return sum(n for folder, n in counts.items() if folder == prefix or folder.startswith(prefix + "/"))


def main(argv: list[str]) -> int:
    root = Path(argv[1]) if len(argv) > 1 else Path(__file__).resolve().parents[1]
    counts = count_tree(root)
    for folder in sorted(counts):
        print(f"{counts[folder]:5d}  {folder}")
    for prefix in ("agrilogic/eval", *PACKAGES):
        print(f"{total(counts, prefix):5d}  {prefix}/ (all)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
