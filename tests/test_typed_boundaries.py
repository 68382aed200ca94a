"""No dict-typed plan or scene crosses a function boundary between ``agrilogic/eval/``, ``agrilogic/sim/``
and ``motion/`` (issue #30, "Done when"): a check over the annotations, read with ``ast`` (nothing imported).

The rule, in three parts:

1. **Boundary.** The three packages are ``eval`` (``agrilogic.eval.*``), ``sim`` (``agrilogic.sim.*``) and
   ``motion`` (``motion.*``). A function crosses a boundary when a module of one package imports it from a
   module of another (``from agrilogic.sim.execute import execute_plan`` in ``eval/``; at any depth of the file,
   ``TYPE_CHECKING`` blocks too). Importing a class brings its constructor (``__init__``, or a dataclass's
   annotated fields) and its public methods; importing a module (``from agrilogic.sim import execute``,
   ``import motion.feasibility``) brings its public functions and classes. A name a package ``__init__``
   re-exports is followed to the module that defines it. Functions used only inside their own package are
   not boundaries: what the check sees is exactly what one package hands another.
2. **Plan or scene by name.** A parameter is a plan or a scene when one of the words of its name (split at
   ``_``) is in :data:`PLAN_OR_SCENE_WORDS`: ``plan``, ``plans``, ``scene``, ``scenes``, ``graph``,
   ``graphs``, ``predicted``, ``admitted``, ``perceived`` (``plan``, ``raw_plan``, ``plan_json``,
   ``scene_json``, ``admitted_scene``, ``graph``, ``gt_graph``, ``predicted``). A return value is one when
   the function's own name has such a word (``def ground_truth_scene(...) -> dict``).
3. **Dict-typed.** Such a parameter or return is a violation when its annotation is loose
   (:func:`loose`): missing (an implicit ``Any``), ``Any``, ``object``, ``dict`` / ``Dict`` / ``Mapping`` /
   ``MutableMapping`` bare or with a value type that is itself loose or a builtin scalar
   (``dict[str, Any]``, ``Mapping[str, object]``), a union with a loose member (``Plan | Mapping[str, Any]``,
   ``Mapping[str, Any] | None``), or a sequence / set / iterable of loose items. ``Plan``, ``Scene``,
   ``Mapping[str, Plan]`` (plans by name, each typed) and a ``TypedDict`` name are not loose.

Run ``python tests/test_typed_boundaries.py`` to print every offender as ``file:line``.
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: package label -> the module-name prefix of its modules
PACKAGES = {"eval": "agrilogic.eval", "sim": "agrilogic.sim", "motion": "motion"}
PLAN_OR_SCENE_WORDS = frozenset({"plan", "plans", "scene", "scenes", "graph", "graphs", "predicted", "admitted",
                                 "perceived"})
MAPPINGS = frozenset({"dict", "Dict", "Mapping", "MutableMapping", "OrderedDict", "defaultdict"})
COLLECTIONS = frozenset({"list", "List", "tuple", "Tuple", "set", "Set", "frozenset", "FrozenSet", "Sequence",
                         "MutableSequence", "Iterable", "Iterator", "Collection"})
LOOSE_NAMES = frozenset({"Any", "object"})
SCALARS = frozenset({"str", "int", "float", "bool", "bytes", "None", "list", "dict", "tuple", "set"})


@dataclass(frozen=True)
class Offender:
    path: str
    line: int
    function: str
    name: str
    annotation: str

    def __str__(self) -> str:
        return f"{self.path}:{self.line}: {self.function}: {self.name}: {self.annotation}"


def _base_name(node: ast.expr) -> str:
    """``Mapping`` for ``Mapping``, ``typing.Mapping``, ``collections.abc.Mapping``."""
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        return node.attr
    return ""


def _args(node: ast.Subscript) -> list[ast.expr]:
    return list(node.slice.elts) if isinstance(node.slice, ast.Tuple) else [node.slice]


def loose(node: ast.expr | None) -> bool:
    """Whether an annotation lets a dict through where a plan or a scene should be typed (rule 3)."""
    if node is None:
        return True
    if isinstance(node, ast.Constant):
        if node.value is None or node.value is Ellipsis:
            return False
        if isinstance(node.value, str):  # a quoted annotation
            try:
                return loose(ast.parse(node.value, mode="eval").body)
            except SyntaxError:
                return True
        return False
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.BitOr):
        return loose(node.left) or loose(node.right)
    if isinstance(node, (ast.Name, ast.Attribute)):
        return _base_name(node) in LOOSE_NAMES | MAPPINGS
    if isinstance(node, ast.Subscript):
        base, args = _base_name(node.value), _args(node)
        if base in ("Optional", "Union"):
            return any(loose(a) for a in args)
        if base in MAPPINGS:
            value = args[-1]
            return loose(value) or _base_name(value) in SCALARS
        if base in COLLECTIONS:
            return any(loose(a) for a in args)
        if base == "Annotated":
            return loose(args[0])
        return False
    return False


def plan_or_scene(name: str) -> bool:
    """Whether a parameter's (or a function's) name says plan or scene (rule 2)."""
    return any(word in PLAN_OR_SCENE_WORDS for word in name.lower().split("_"))


def _module_name(root: Path, path: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _package(module: str) -> str | None:
    for label, prefix in PACKAGES.items():
        if module == prefix or module.startswith(prefix + "."):
            return label
    return None


def _modules(root: Path) -> dict[str, Path]:
    out: dict[str, Path] = {}
    for prefix in PACKAGES.values():
        base = root.joinpath(*prefix.split("."))
        for f in sorted(base.rglob("*.py")):
            out[_module_name(root, f)] = f
    return out


def _parsed(path: Path) -> ast.Module:
    return ast.parse(path.read_text(encoding="utf-8"), str(path))


def _top_level(tree: ast.Module) -> dict[str, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef]:
    return {n.name: n for n in tree.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))}


def _source_module(module: str, path: Path, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _resolve(name: str, module: str, modules: Mapping[str, Path], depth: int = 0) -> tuple[str, str] | None:
    """(defining module, name) of ``module.name``, following a package's re-export once or twice."""
    path = modules[module]
    tree = _parsed(path)
    if name in _top_level(tree):
        return module, name
    if depth > 2:
        return None
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            source = _source_module(module, path, node)
            for alias in node.names:
                if (alias.asname or alias.name) == name and source in modules:
                    return _resolve(alias.name, source, modules, depth + 1)
    return None


def boundaries(root: Path) -> set[tuple[str, str]]:
    """(module, top-level name) of every function or class one of the three packages imports from another."""
    modules = _modules(root)
    out: set[tuple[str, str]] = set()

    def whole_module(target: str) -> None:
        out.update((target, n) for n in _top_level(_parsed(modules[target])) if not n.startswith("_"))

    for module, path in modules.items():
        mine = _package(module)
        for node in ast.walk(_parsed(path)):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name in modules and _package(alias.name) not in (None, mine):
                        whole_module(alias.name)
            elif isinstance(node, ast.ImportFrom):
                source = _source_module(module, path, node)
                for alias in node.names:
                    full = f"{source}.{alias.name}"
                    if full in modules and _package(full) not in (None, mine):
                        whole_module(full)
                    elif (source in modules and (hit := _resolve(alias.name, source, modules)) is not None
                          and _package(hit[0]) not in (None, mine)):
                        out.add(hit)
    return out


def _is_dataclass(node: ast.ClassDef) -> bool:
    for dec in node.decorator_list:
        target = dec.func if isinstance(dec, ast.Call) else dec
        if _base_name(target) == "dataclass":
            return True
    return False


def _function_offenders(fn: ast.FunctionDef | ast.AsyncFunctionDef, qualname: str, rel: str,
                        method: bool) -> Iterator[Offender]:
    args = [*fn.args.posonlyargs, *fn.args.args, *fn.args.kwonlyargs]
    if fn.args.vararg:
        args.append(fn.args.vararg)
    if fn.args.kwarg:
        args.append(fn.args.kwarg)
    if method and args and args[0].arg in ("self", "cls"):
        args = args[1:]
    for a in args:
        if plan_or_scene(a.arg) and loose(a.annotation):
            shown = ast.unparse(a.annotation) if a.annotation is not None else "(no annotation)"
            yield Offender(rel, a.lineno, qualname, a.arg, shown)
    if fn.name != "__init__" and plan_or_scene(fn.name.strip("_")) and loose(fn.returns):
        shown = ast.unparse(fn.returns) if fn.returns is not None else "(no annotation)"
        yield Offender(rel, fn.lineno, qualname, "return", shown)


def offenders(root: Path) -> list[Offender]:
    """Every dict-typed plan or scene on a boundary between eval/, sim/ and motion/ (rules 1-3)."""
    modules = _modules(root)
    found: list[Offender] = []
    for module, name in sorted(boundaries(root)):
        path = modules[module]
        rel = path.relative_to(root).as_posix()
        node = _top_level(_parsed(path))[name]
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            found += _function_offenders(node, name, rel, method=False)
            continue
        if _is_dataclass(node):
            for field in node.body:
                if (isinstance(field, ast.AnnAssign) and isinstance(field.target, ast.Name)
                        and plan_or_scene(field.target.id) and loose(field.annotation)
                        and "ClassVar" not in ast.unparse(field.annotation)):
                    found.append(Offender(rel, field.lineno, f"{name}(field)", field.target.id,
                                          ast.unparse(field.annotation)))
        for member in node.body:
            if isinstance(member, (ast.FunctionDef, ast.AsyncFunctionDef)) and (
                    member.name == "__init__" or not member.name.startswith("_")):
                static = any(_base_name(d) == "staticmethod" for d in member.decorator_list)
                found += _function_offenders(member, f"{name}.{member.name}", rel, method=not static)
    return sorted(set(found), key=lambda o: (o.path, o.line, o.name))


# --- the rule on small trees -------------------------------------------------------------------------------------


def _tree(tmp_path: Path, files: Mapping[str, str]) -> Path:
    for rel, text in files.items():
        f = tmp_path / rel
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text, encoding="utf-8")
    for pkg in ("agrilogic", "agrilogic/eval", "agrilogic/sim", "motion"):
        (tmp_path / pkg).mkdir(parents=True, exist_ok=True)
        (tmp_path / pkg / "__init__.py").touch()
    return tmp_path


EVAL_CALLS_SIM = "from agrilogic.sim.execute import execute_plan\n\ndef run(p):\n    return execute_plan(p)\n"


def test_a_dict_typed_plan_parameter_on_a_boundary_fails(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "agrilogic/sim/execute.py": ("from typing import Any\n\n"
                                     "def execute_plan(plan: dict[str, Any]) -> None:\n    pass\n"),
        "agrilogic/eval/run.py": EVAL_CALLS_SIM,
    })
    assert [str(o) for o in offenders(root)] == [
        "agrilogic/sim/execute.py:3: execute_plan: plan: dict[str, Any]"]


def test_a_typed_plan_parameter_passes(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "agrilogic/sim/execute.py": ("from agrilogic.plan import Plan\n\n"
                                     "def execute_plan(plan: Plan) -> None:\n    pass\n"),
        "agrilogic/eval/run.py": EVAL_CALLS_SIM,
    })
    assert offenders(root) == []


def test_only_functions_another_package_imports_are_boundaries(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "agrilogic/sim/execute.py": "def execute_plan(plan: dict) -> None:\n    pass\n",
        "agrilogic/sim/other.py": "from agrilogic.sim.execute import execute_plan\n",  # the same package
        "agrilogic/eval/run.py": "from agrilogic.sim import execute\n",  # a whole module: its functions count
    })
    assert [o.function for o in offenders(root)] == ["execute_plan"]
    (root / "agrilogic/eval/run.py").write_text("x = 1\n", encoding="utf-8")
    assert offenders(root) == []


def test_classes_methods_dataclass_fields_returns_and_re_exports(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "motion/feasibility.py": (
            "from collections.abc import Mapping\nfrom typing import Any\nfrom dataclasses import dataclass\n\n"
            "class Gate:\n"
            "    def __init__(self, scene: Mapping[str, object]) -> None:\n        pass\n"
            "    def screen(self, raw_plan: 'Plan | Mapping[str, Any]', seed: int) -> None:\n        pass\n"
            "    def _private(self, plan: dict) -> None:\n        pass\n"
            "    def screen_plan(self, plan: Plan, plans_by_arm: Mapping[str, Plan]) -> None:\n        pass\n\n"
            "@dataclass(frozen=True)\nclass SimScene:\n    graph: dict[str, Any]\n    width_px: int\n\n"
            "def ground_truth_scene(x: int) -> dict[str, Any]:\n    return {}\n"),
        "motion/__init__.py": "from motion.feasibility import Gate, SimScene, ground_truth_scene\n",
        "agrilogic/sim/use.py": "from motion import Gate, SimScene, ground_truth_scene\n",
    })
    assert [f"{o.line} {o.function} {o.name}" for o in offenders(root)] == [
        "6 Gate.__init__ scene", "8 Gate.screen raw_plan", "17 SimScene(field) graph",
        "20 ground_truth_scene return"]


@pytest.mark.parametrize(("annotation", "is_loose"), [
    ("dict", True), ("dict[str, Any]", True), ("Mapping[str, object]", True), ("Any", True), ("object", True),
    ("typing.Mapping[str, Any]", True), ("Mapping[str, Any] | None", True), ("Plan | Mapping[str, Any]", True),
    ("Optional[dict]", True), ("Sequence[Mapping[str, Any]]", True), ("'dict[str, Any]'", True),
    ("dict[str, str]", True), ("Plan", False), ("Scene | None", False), ("Mapping[str, Plan]", False),
    ("Sequence[Plan]", False), ("PlanJson", False), ("Path", False), ("str", False),
])
def test_which_annotations_are_loose(annotation: str, is_loose: bool) -> None:
    assert loose(ast.parse(annotation, mode="eval").body) is is_loose


@pytest.mark.parametrize(("name", "says"), [
    ("plan", True), ("plans", True), ("raw_plan", True), ("plan_json", True), ("scene_json", True),
    ("graph", True), ("gt_graph", True), ("predicted", True), ("admitted_scene", True),
    ("planner", False), ("planned_s", False), ("scene_dir", True), ("config", False), ("seed", False),
])
def test_which_names_say_plan_or_scene(name: str, says: bool) -> None:
    assert plan_or_scene(name) is says


def test_no_annotation_is_an_implicit_any(tmp_path: Path) -> None:
    root = _tree(tmp_path, {
        "agrilogic/sim/execute.py": "def execute_plan(plan, scene_dir: str) -> None:\n    pass\n",
        "agrilogic/eval/run.py": EVAL_CALLS_SIM,
    })
    assert [str(o) for o in offenders(root)] == ["agrilogic/sim/execute.py:1: execute_plan: plan: (no annotation)"]


# --- the tree ----------------------------------------------------------------------------------------------------


def test_the_tree_has_boundaries_to_check() -> None:
    """The check sees the real crossings (it would pass vacuously if the import reading broke)."""
    found = boundaries(ROOT)
    assert ("agrilogic.sim.execute", "execute_plan") in found
    assert ("motion.feasibility", "FeasibilityGate") in found


def test_no_dict_typed_plan_or_scene_crosses_eval_sim_motion() -> None:
    found = offenders(ROOT)
    assert not found, f"{len(found)} dict-typed plans or scenes cross a boundary:\n" + "\n".join(map(str, found))


if __name__ == "__main__":
    listed = offenders(ROOT)
    print("\n".join(map(str, listed)))
    print(f"{len(listed)} offenders", file=sys.stderr)
    sys.exit(1 if listed else 0)
