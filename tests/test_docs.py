"""The docs describe the system as it is (issue #29): Markdown tables are whole, history is in
CHANGELOG.md (no "issue #N" in README.md or docs/), and CHANGELOG.md has its "## Unreleased" section."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def _tables(text: str) -> list[tuple[int, list[str]]]:
    """(first line number, lines) of every run of lines starting with '|' outside code fences."""
    out: list[tuple[int, list[str]]] = []
    fenced = False
    run: list[str] = []
    start = 0
    for n, line in enumerate([*text.splitlines(), ""], 1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
        if not fenced and line.lstrip().startswith("|"):
            if not run:
                start = n
            run.append(line.strip())
        elif run:
            out.append((start, run))
            run = []
    return out


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_every_table_has_its_header_and_separator(page: Path) -> None:
    for start, rows in _tables(page.read_text(encoding="utf-8")):
        assert len(rows) >= 2 and re.fullmatch(r"\|(\s*:?-+:?\s*\|)+", rows[1]), (
            f"{page.name}:{start}: a table without its header row and separator (a row split off by a paragraph?)")


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_no_history_in_the_docs(page: Path) -> None:
    lines = page.read_text(encoding="utf-8").splitlines()
    hits = [f"{page.name}:{n}: {line.strip()}" for n, line in enumerate(lines, 1) if re.search(r"\bissues? #\d+", line)]
    assert not hits, "history belongs in CHANGELOG.md:\n" + "\n".join(hits)


def test_the_changelog_has_an_unreleased_section() -> None:
    text = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert "\n## Unreleased\n" in text


# --- Module paths and names in the docs exist (issue #30: the tree was reshaped; the docs must follow). ---
# Three checks, each over README.md and docs/*.md:
# - a path from the repository root into a code package (`agrilogic/...py`, `motion/...py`, `perception/...py`,
#   or a folder `agrilogic/.../`) names a file or folder of the tree;
# - any other `....py` (a relative `sim/execute.py`, a bare `gates.py`) is the tail of a file in the tree;
# - a dotted name under `agrilogic.` or `motion.` (`agrilogic.solver.ruleset.RuleSet`) is a module, then names
#   defined in it (read with ast, nothing imported); a format id such as `agrilogic.motion.report/1` is no module.
# Markdown links to local files must resolve as well.
import ast  # noqa: E402
import subprocess  # noqa: E402

CODE_ROOTS = ("agrilogic", "motion", "perception")
ROOT_PATH = re.compile(r"(?<![\w/.\-])((?:agrilogic|motion|perception)/(?:[\w/]*\w\.py\b|(?:\w+/)+(?![\w.\-])))")
ANY_PY = re.compile(r"(?<![\w/.\-])((?:\.\./)?[\w/\-]*\w\.py)\b")
DOTTED = re.compile(r"(?<![\w/.\-])((?:agrilogic|motion)(?:\.\w+)++)(?![\w/])")
LINK = re.compile(r"\]\(([^)\s]+)\)")
# .py files the docs name that are not this project's: the RealSense ROS driver's launch file.
FOREIGN_PY = frozenset({"rs_launch.py"})


def _tree_files(root: Path) -> list[str]:
    """The repository's files (tracked and untracked, not ignored), as posix paths from the root."""
    out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"], cwd=root,
                         capture_output=True, text=True, check=True).stdout
    return [f for f in out.splitlines() if (root / f).is_file()]


def _defined_names(body: list[ast.stmt]) -> set[str]:
    names: set[str] = set()
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names |= {t.id for t in node.targets if isinstance(t, ast.Name)}
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            names |= {(a.asname or a.name).split(".")[0] for a in node.names}
        elif isinstance(node, (ast.If, ast.Try)):
            names |= _defined_names(node.body)
    return names


def _dotted_exists(root: Path, dotted: str) -> bool:
    """A module (the longest prefix that is a package or a .py file), then a name in it, then one in that class."""
    parts = dotted.split(".")
    module: Path | None = None
    rest: list[str] = parts
    for i in range(len(parts), 0, -1):
        base = root.joinpath(*parts[:i])
        if (base / "__init__.py").is_file():
            module, rest = base / "__init__.py", parts[i:]
            break
        if base.with_suffix(".py").is_file():
            module, rest = base.with_suffix(".py"), parts[i:]
            break
    if module is None:
        return False
    body = ast.parse(module.read_text(encoding="utf-8")).body
    for name in rest[:2]:
        if name not in _defined_names(body):
            return False
        classes = [n for n in body if isinstance(n, ast.ClassDef) and n.name == name]
        if not classes:
            return True
        body = classes[0].body
    return True


def stale_references(page: str, text: str, root: Path, files: list[str]) -> list[str]:
    """'page:line: name' for every module path, .py file, dotted module name or local link not in the tree."""
    hits: list[str] = []
    base = (root / page).parent
    for n, line in enumerate(text.splitlines(), 1):
        missing = [m for m in ROOT_PATH.findall(line) if not (root / m).exists()]
        for token in ANY_PY.findall(line):
            tail = token.removeprefix("../")
            if tail.startswith(CODE_ROOTS) or tail in FOREIGN_PY:
                continue
            if not any(f == tail or f.endswith("/" + tail) for f in files):
                missing.append(token)
        missing += [d for d in DOTTED.findall(line) if not _dotted_exists(root, d)]
        for target in LINK.findall(line):
            local = target.split("#")[0]
            if local and not re.match(r"[a-z][a-z0-9+.\-]*:", local) and not (base / local).exists():
                missing.append(target)
        hits += [f"{page}:{n}: {m}" for m in missing]
    return hits


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_every_module_path_and_name_in_the_docs_exists(page: Path) -> None:
    files = _tree_files(ROOT)
    hits = stale_references(page.relative_to(ROOT).as_posix(), page.read_text(encoding="utf-8"), ROOT, files)
    assert not hits, "the docs name modules that are not in the tree:\n" + "\n".join(hits)


@pytest.mark.parametrize("made_up", [
    "the runtime (`agrilogic/ruleset.py`)", "see agrilogic/sim/robot_exec.py:40", "a folder `motion/nowhere/`",
    "`trial/plan.py`", "[ruleset](../agrilogic/ruleset.py)", "`agrilogic.ruleset.RuleSet`",
    "`agrilogic.gates.GateConfig`", "`motion.gate_config.GateConfig`", "`agrilogic.verify.Verifier.no_such_method`",
])
def test_a_stale_module_reference_is_reported(made_up: str) -> None:
    files = _tree_files(ROOT)
    assert stale_references("docs/x.md", f"text\n{made_up}\n", ROOT, files), made_up


@pytest.mark.parametrize("real", [
    "`agrilogic/solver/ruleset.py`", "[ruleset](../agrilogic/solver/ruleset.py)", "`agrilogic/eval/trial/`",
    "`sim/execute.py`", "`agrilogic.solver.ruleset.RuleSet`", "`agrilogic.gates.AdmissionConfig`",
    "`motion.gate_config.MotionGateConfig`", "`agrilogic.verify.Verifier.check_plan`", "`agrilogic.motion.report/1`",
])
def test_a_live_module_reference_passes(real: str) -> None:
    files = _tree_files(ROOT)
    assert not stale_references("docs/x.md", f"text\n{real}\n", ROOT, files), real
