"""Shared fixtures and builders for the core test suite.

Under ``--import-mode=importlib`` test modules cannot import this file, so the
builders are handed out as the ``b`` fixture (a namespace of plain functions) and
everything expensive (the parsed rules, the verifier, the rule planner) is built
once per session.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import io
import json
import re
import sys
from collections.abc import Callable, Iterable, Sequence
from importlib.machinery import ModuleSpec
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import pytest

from agrilogic.cli import main
from agrilogic.facts import FactSet, build_facts
from agrilogic.gates import AdmissionConfig
from agrilogic.planners.rules import RulePlanner
from agrilogic.scene import scene_from_json
from agrilogic.solver.ruleset import RuleSet
from agrilogic.verify import CheckResult, Verifier

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
FIXTURES = Path(__file__).resolve().parent / "fixtures"
GOLDEN = Path(__file__).resolve().parent / "golden"
ASP = ROOT / "asp"


#: Helper modules beside this file that tests import by name: tests/NAME.py is ``import NAME``.
HELPERS = ("solver_oracle", "hand_canopy")


class _Helpers(importlib.abc.MetaPathFinder):
    """Finds :data:`HELPERS` (``--import-mode=importlib`` cannot import a sibling file by name;
    this conftest is imported before every test module). A helper is loaded when first imported,
    so the simulator's ``hand_canopy`` costs nothing to the tests that never use it."""

    def find_spec(self, fullname: str, path: object = None, target: object = None) -> ModuleSpec | None:
        if fullname not in HELPERS:
            return None
        return importlib.util.spec_from_file_location(fullname, Path(__file__).with_name(f"{fullname}.py"))


if not any(isinstance(f, _Helpers) for f in sys.meta_path):
    sys.meta_path.append(_Helpers())


# ---------------------------------------------------------------------------
# Builders (plain data: scenes and plans exactly as a user writes them)
# ---------------------------------------------------------------------------
def obj(
    i: int,
    cls: str,
    bbox: Sequence[float] = (0, 0, 10, 10),
    score: float | None = None,
    attrs: Iterable[str] | None = None,
    **extra: Any,
) -> dict[str, Any]:
    out: dict[str, Any] = {"id": i, "class": cls, "bbox": list(bbox)}
    if score is not None:
        out["score"] = score
    if attrs is not None:
        out["attributes"] = list(attrs)
    out.update(extra)
    return out


def fruit(
    i: int,
    colour: str | None = None,
    bbox: Sequence[float] = (0, 0, 10, 10),
    score: float | None = None,
) -> dict[str, Any]:
    return obj(i, "fruit", bbox, score, [colour] if colour else None)


def leaf(i: int, bbox: Sequence[float] = (0, 0, 10, 10), score: float | None = None) -> dict[str, Any]:
    return obj(i, "leaf", bbox, score)


def rel(s: int, p: str, o: int, score: float | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"subject": s, "predicate": p, "object": o}
    if score is not None:
        out["score"] = score
    return out


def scene(
    objects: Iterable[dict[str, Any]],
    relations: Iterable[dict[str, Any]] = (),
    scene_id: str = "test",
    **extra: Any,
) -> dict[str, Any]:
    return {"scene_id": scene_id, "objects": list(objects), "relations": list(relations), **extra}


def push(j: int, displacement: float | None = 0.08, arm: str = "secondary") -> dict[str, Any]:
    out: dict[str, Any] = {"primitive": "push", "arm": arm, "object_id": j}
    if displacement is not None:
        out["displacement"] = displacement
    return out


def approach(i: int, arm: str = "primary") -> dict[str, Any]:
    return {"primitive": "approach", "arm": arm, "object_id": i}


def plan(
    task: str,
    target: int | None,
    coop: bool,
    actions: Iterable[dict[str, Any]],
    attrs: Iterable[Sequence[Any]] = (),
    rels: Iterable[Sequence[Any]] = (),
) -> dict[str, Any]:
    return {
        "task": task,
        "target_id": target,
        "cooperation": coop,
        "actions": list(actions),
        "evidence": {"attributes": [list(a) for a in attrs], "relations": [list(r) for r in rels]},
    }


def facts_of(raw: dict[str, Any], tau_det: float = 0.05, k_rel: int = 100) -> FactSet:
    return build_facts(scene_from_json(raw, "<test>"), AdmissionConfig(tau_det=tau_det, k_rel=k_rel))


def codes(result: CheckResult) -> set[str]:
    return {v.code for v in result.violations}


def read_rule_line(rule: str) -> str:
    """The source line a ``rule`` field (``asp/verify/x.lp:N`` or a user path) points at."""
    m = re.fullmatch(r"(?P<file>.+):(?P<line>\d+)", rule)
    assert m, f"rule {rule!r} is not FILE:LINE"
    path = Path(m.group("file"))
    if not path.is_absolute():
        path = ROOT / path
    lines = path.read_text(encoding="utf-8").splitlines()
    n = int(m.group("line"))
    assert 1 <= n <= len(lines), f"{rule}: line out of range"
    return lines[n - 1]


BUILDERS = SimpleNamespace(
    obj=obj,
    fruit=fruit,
    leaf=leaf,
    rel=rel,
    scene=scene,
    push=push,
    approach=approach,
    plan=plan,
    facts_of=facts_of,
    codes=codes,
    read_rule_line=read_rule_line,
    ROOT=ROOT,
    EXAMPLES=EXAMPLES,
    FIXTURES=FIXTURES,
    GOLDEN=GOLDEN,
    ASP=ASP,
)


@pytest.fixture(scope="session")
def b() -> SimpleNamespace:
    """Builders for scenes, plans and FACT sets (see the module docstring)."""
    return BUILDERS


# ---------------------------------------------------------------------------
# The core objects, built once
# ---------------------------------------------------------------------------
@pytest.fixture(scope="session")
def rules() -> RuleSet:
    return RuleSet.load()


@pytest.fixture(scope="session")
def verifier(rules: RuleSet) -> Verifier:
    return Verifier(rules)


@pytest.fixture(scope="session")
def planner(rules: RuleSet, verifier: Verifier) -> RulePlanner:
    return RulePlanner(rules, verifier)


@pytest.fixture(scope="session")
def two_leaves() -> FactSet:
    """Ripe fruit 1 behind leaves 2 and 3 (the rule-file tests' scene)."""
    return facts_of(scene([fruit(1, "red"), leaf(2), leaf(3), obj(4, "stem")],
                          [rel(1, "occluded", 2), rel(1, "occluded", 3)]))


#: Harvest fruit 1 after pushing leaf 2: valid on :func:`two_leaves` with the packaged rules.
ONE_PUSH: dict[str, Any] = {"task": "harvest", "target_id": 1, "cooperation": True,
                            "actions": [push(2), approach(1)]}


@pytest.fixture(scope="session")
def one_push() -> dict[str, Any]:
    """:data:`ONE_PUSH` (a fresh copy: a test may not change what the others see)."""
    return {**ONE_PUSH, "actions": [dict(a) for a in ONE_PUSH["actions"]]}


@pytest.fixture(scope="session")
def check(verifier: Verifier) -> Callable[[dict[str, Any], Any], CheckResult]:
    """check(scene_json, plan_json) -> CheckResult with the packaged rules."""

    def run(raw_scene: dict[str, Any], raw_plan: Any) -> CheckResult:
        return verifier.check(facts_of(raw_scene), raw_plan)

    return run


# ---------------------------------------------------------------------------
# The CLI in-process
# ---------------------------------------------------------------------------
@pytest.fixture
def cli(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> Callable[..., SimpleNamespace]:
    """cli(*argv, stdin=None) -> namespace(rc, out, err, json) via agrilogic.cli.main."""

    def run(*argv: str | Path, stdin: str | None = None) -> SimpleNamespace:
        capsys.readouterr()
        if stdin is not None:
            monkeypatch.setattr("sys.stdin", io.StringIO(stdin))
        rc = main([str(a) for a in argv])
        captured = capsys.readouterr()
        try:
            parsed = json.loads(captured.out)
        except ValueError:
            parsed = None
        return SimpleNamespace(rc=rc, out=captured.out, err=captured.err, json=parsed)

    return run


@pytest.fixture
def write_json(tmp_path: Path) -> Callable[[str, Any], Path]:
    def write(name: str, value: Any) -> Path:
        path = tmp_path / name
        path.write_text(json.dumps(value), encoding="utf-8")
        return path

    return write
