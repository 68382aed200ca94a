"""The import graph of the project's packages, read from the source with ``ast``: no cycle,
and data flows one way through the stages (/work/shared/STYLE.md: "motion/ and perception/
never import planners").

Every ``import`` and ``from ... import`` counts, at any depth of the file: inside functions and
under ``if TYPE_CHECKING:`` too, because an import moved into a function hides a cycle rather
than removing it. ``from pkg import name`` is an edge to ``pkg.name`` when that is a module,
else to ``pkg``; relative imports are resolved against the importing module's package.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator, Mapping
from functools import lru_cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("agrilogic", "motion", "perception")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


@lru_cache(maxsize=1)
def _modules() -> Mapping[str, Path]:
    return {_module_name(f): f for pkg in PACKAGES for f in sorted((ROOT / pkg).rglob("*.py"))}


def _owner(name: str, modules: Mapping[str, Path]) -> str | None:
    """The project module ``name`` refers to (its longest prefix that is a module), if any."""
    while name and name not in modules:
        name = name.rpartition(".")[0]
    return name or None


def _imported(module: str, path: Path, modules: Mapping[str, Path]) -> Iterator[str]:
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if (target := _owner(alias.name, modules)) is not None:
                    yield target
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            for alias in node.names:
                full = f"{source}.{alias.name}"
                target = full if full in modules else _owner(source, modules)
                if target is not None:
                    yield target


@lru_cache(maxsize=1)
def import_graph() -> Mapping[str, frozenset[str]]:
    """module -> the project modules it imports (itself excluded)."""
    modules = _modules()
    return {m: frozenset(t for t in _imported(m, p, modules) if t != m) for m, p in modules.items()}


def cycles(graph: Mapping[str, frozenset[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work: list[tuple[str, Iterator[str]]] = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                elif child in on_stack:
                    low[v] = min(low[v], index[child])
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[v])
            if low[v] == index[v]:
                component: list[str] = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    component.append(w)
                    if w == v:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return sorted(found)


def test_the_graph_sees_imports_inside_functions_and_submodules(tmp_path: Path) -> None:
    graph = import_graph()
    assert len(graph) > 100  # every module of the three packages
    assert "agrilogic.verify" in graph["agrilogic"]  # from agrilogic.verify import ... (package init)
    assert "agrilogic.ontology" in graph["agrilogic.verify"]
    source = tmp_path / "probe.py"
    source.write_text(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from agrilogic.sim.bundle import SimScene\n"
        "def f():\n    from agrilogic import verify\n    import motion.feasibility\n"
        "    from . import outcome\n    from .rest import wait_for_rest\n    import numpy\n",
        encoding="utf-8")
    found = set(_imported("agrilogic.sim.probe", source, _modules()))
    assert found == {"agrilogic.sim.bundle", "agrilogic.verify", "motion.feasibility",
                     "agrilogic.sim.outcome", "agrilogic.sim.rest"}


def test_cycle_finder_reports_each_cycle_once() -> None:
    graph = {"a": frozenset({"b"}), "b": frozenset({"c"}), "c": frozenset({"a"}),
             "d": frozenset({"e"}), "e": frozenset({"d", "a"}), "f": frozenset()}
    assert cycles(graph) == [["a", "b", "c"], ["d", "e"]]


def test_no_import_cycle_among_the_projects_modules() -> None:
    found = cycles(import_graph())
    assert not found, "import cycles (move what both sides need into a lower module):\n" + "\n".join(
        "  " + " <-> ".join(c) for c in found)


def _edges_into(sources: tuple[str, ...], targets: tuple[str, ...]) -> list[tuple[str, str]]:
    return sorted((m, t) for m, imported in import_graph().items() if m.startswith(sources)
                  for t in imported if t.startswith(targets))


def test_motion_and_perception_never_import_the_planners() -> None:
    """The stage direction: perception -> agrilogic (facts -> planners <-> verify) -> motion;
    planners reach motion only through the feasibility gate, never the other way."""
    bad = _edges_into(("motion", "perception"), ("agrilogic.planners",))
    assert not bad, f"stage direction broken: {bad}"


def test_earlier_stages_never_import_later_ones() -> None:
    """perception and motion sit below execution (agrilogic.sim) and evaluation (agrilogic.eval),
    and perception below motion: they use only agrilogic's values (scene, errors, violations);
    execution sits below evaluation."""
    assert not _edges_into(("motion", "perception"), ("agrilogic.sim", "agrilogic.eval"))
    assert not _edges_into(("perception",), ("motion",))
    # execution runs the plans it is given: it never reaches back into planning or evaluation
    assert not _edges_into(("agrilogic.sim",), ("agrilogic.planners", "agrilogic.eval"))
