"""benchmarks/tree_env.py: a tree runs with PYTHONPATH=<tree>, its package-dir packages mapped into it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))

import tree_env as te  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def test_package_dirs_of_the_projects_pyproject() -> None:
    dirs = te.package_dirs((ROOT / "pyproject.toml").read_text(), ROOT)
    assert dirs["agrilogic.asp"] == str(ROOT / "asp")
    assert dirs["agrilogic.ontology_data"] == str(ROOT / "ontology")


def test_package_dirs_leave_out_the_root_entry(tmp_path: Path) -> None:
    text = '[tool.setuptools]\npackage-dir = { "" = "src", "a.data" = "data" }\n'
    assert te.package_dirs(text, tmp_path) == {"a.data": str(tmp_path / "data")}
    assert te.package_dirs("[project]\nname = 'x'\n", tmp_path) == {}


def test_the_data_package_loads_from_the_tree(fake_tree: Path, tmp_path: Path) -> None:
    env = te.tree_env(fake_tree, te.write_boot(tmp_path / "boot"))
    origins = te.check_tree(sys.executable, fake_tree, env, tmp_path)
    assert origins["agrilogic"] == str(fake_tree / "agrilogic" / "__init__.py")
    assert origins["agrilogic.asp"] == str(fake_tree / "asp" / "__init__.py")
    code = "import importlib.resources as r; print(sorted(p.name for p in r.files('agrilogic.asp').iterdir()))"
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path, capture_output=True, text=True,
                         check=True).stdout
    assert json.loads(out.replace("'", '"')) == ["__init__.py", "rules.lp"]


def test_without_the_mapping_the_data_package_is_not_the_trees(fake_tree: Path, tmp_path: Path) -> None:
    """PYTHONPATH alone: agrilogic.asp is the installed checkout's (the editable finder), or none."""
    env = te.tree_env(fake_tree, te.write_boot(tmp_path / "boot")) | {te.DIRS_VAR: "{}"}
    with pytest.raises(te.TreeError, match="agrilogic.asp loads from"):
        te.check_tree(sys.executable, fake_tree, env, tmp_path)


def test_a_package_outside_the_tree_is_refused(fake_tree: Path, tmp_path: Path) -> None:
    (fake_tree / "motion" / "__init__.py").unlink()
    (fake_tree / "motion").rmdir()
    env = te.tree_env(fake_tree, te.write_boot(tmp_path / "boot"))
    with pytest.raises(te.TreeError, match="motion loads from"):
        te.check_tree(sys.executable, fake_tree, env, tmp_path)
