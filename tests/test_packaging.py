"""Packaging: every package is listed in pyproject.toml, and a non-editable wheel carries the
rule files, the ontology and the JSON Schemas (so ``pip install .`` works without the checkout)."""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
#: top-level source folder -> the import name it ships as
ROOTS = {
    "agrilogic": "agrilogic",
    "motion": "motion",
    "perception": "perception",
    "asp": "agrilogic.asp",
    "ontology": "agrilogic.ontology_data",
}


#: Data folders shipped as packages without an ``__init__.py`` (listed in pyproject, so setuptools does
#: not warn "Package would be ignored" for them); each must hold the data its package-data names.
DATA_PACKAGES = {"agrilogic.prompts": "*.txt", "agrilogic.schemas": "*.json", "perception.shipped": "*/config.json"}


def _packages_on_disk() -> set[str]:
    found: set[str] = set()
    for folder, name in ROOTS.items():
        base = ROOT / folder
        if not base.is_dir():
            continue
        for init in base.rglob("__init__.py"):
            if "__pycache__" in init.parts or any(p.endswith(".egg-info") for p in init.parts):
                continue
            rel = init.parent.relative_to(base).parts
            found.add(".".join((name, *rel)))
    return found


def test_every_package_is_listed() -> None:
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    missing = _packages_on_disk() - listed
    assert not missing, f"add to [tool.setuptools] packages: {sorted(missing)}"


def _source_dir(name: str) -> Path:
    """Where setuptools finds package ``name`` (honouring [tool.setuptools] package-dir)."""
    pkg_dir = PYPROJECT["tool"]["setuptools"].get("package-dir", {})
    for prefix in sorted(pkg_dir, key=len, reverse=True):
        if name == prefix or name.startswith(prefix + "."):
            rest = name[len(prefix) :].lstrip(".")
            base = ROOT / pkg_dir[prefix]
            return base / Path(*rest.split(".")) if rest else base
    return ROOT / Path(*name.split("."))


def test_every_listed_package_exists() -> None:
    for name in PYPROJECT["tool"]["setuptools"]["packages"]:
        if name in DATA_PACKAGES:
            assert any(_source_dir(name).glob(DATA_PACKAGES[name])), name
        else:
            assert (_source_dir(name) / "__init__.py").is_file(), name


def test_data_packages_are_listed_with_their_data() -> None:
    listed = set(PYPROJECT["tool"]["setuptools"]["packages"])
    data = PYPROJECT["tool"]["setuptools"]["package-data"]
    for name in DATA_PACKAGES:
        assert name in listed, f"list {name} in [tool.setuptools] packages (else setuptools warns it is ignored)"
        assert name in data, name


def test_data_folders_are_mapped() -> None:
    pkg_dir = PYPROJECT["tool"]["setuptools"]["package-dir"]
    assert pkg_dir["agrilogic.asp"] == "asp"
    assert pkg_dir["agrilogic.ontology_data"] == "ontology"
    data = PYPROJECT["tool"]["setuptools"]["package-data"]
    assert any(p.endswith(".lp") for p in data["agrilogic.asp"])
    assert any(p.endswith(".yaml") for p in data["agrilogic.ontology_data"])
    assert any(p.endswith(".json") for p in data["agrilogic.schemas"])
    assert any(p.endswith(".txt") for p in data["agrilogic.prompts"])


def test_console_script() -> None:
    assert PYPROJECT["project"]["scripts"]["agrilogic"] == "agrilogic.__main__:entrypoint"


def _can_build() -> str | None:
    if importlib.util.find_spec("setuptools") is None:
        return "setuptools is not installed in this environment"
    import setuptools

    if int(setuptools.__version__.split(".")[0]) < 68:
        return f"setuptools {setuptools.__version__} < 68 (pyproject's build requirement)"
    if int(setuptools.__version__.split(".")[0]) < 70 and importlib.util.find_spec("wheel") is None:
        return "the 'wheel' package is not installed in this environment"
    return None


@pytest.fixture(scope="module")
def wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    why = _can_build()
    if why:
        pytest.skip(why)
    work = tmp_path_factory.mktemp("wheel")
    src = work / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info", "*.pyc", "build", "dist")
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        if (ROOT / name).is_file():
            shutil.copy2(ROOT / name, src / name)
    if not (src / "README.md").exists():  # pyproject names it; another change may not have written it yet
        (src / "README.md").write_text("# agrilogic\n")
    for folder in ROOTS:
        if (ROOT / folder).is_dir():
            shutil.copytree(ROOT / folder, src / folder, ignore=ignore)
    out = work / "dist"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "--no-cache-dir",
            "-v",  # the build backend's own warnings (test_build_prints_no_packaging_warning)
            "-w",
            str(out),
            str(src),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    if proc.returncode != 0 and ("No module named" in proc.stderr or "Cannot import" in proc.stderr):
        pytest.skip(f"cannot build here: {proc.stderr.strip().splitlines()[-1]}")
    assert proc.returncode == 0, proc.stderr
    (whl,) = out.glob("agrilogic-*.whl")
    (work / "build.log").write_text(proc.stdout + proc.stderr, encoding="utf-8")
    return whl


def test_build_prints_no_packaging_warning(wheel: Path) -> None:
    log = (wheel.parent.parent / "build.log").read_text(encoding="utf-8")
    assert "would be ignored" not in log, [line for line in log.splitlines() if "absent from the" in line]


def test_wheel_contains_the_data_files(wheel: Path) -> None:
    names = set(zipfile.ZipFile(wheel).namelist())
    for lp in sorted((ROOT / "asp").rglob("*.lp")):
        assert "agrilogic/asp/" + lp.relative_to(ROOT / "asp").as_posix() in names, lp
    for yml in sorted((ROOT / "ontology").glob("*.yaml")):
        assert f"agrilogic/ontology_data/{yml.name}" in names
    for js in sorted((ROOT / "agrilogic" / "schemas").glob("*.json")):
        assert f"agrilogic/schemas/{js.name}" in names
    assert "agrilogic/asp/verify/precondition.lp" in names
    assert "agrilogic/ontology_data/greenhouse.yaml" in names
    assert "agrilogic/prompts/plan.txt" in names
    for shipped in sorted((ROOT / "perception" / "shipped").glob("*/config.json")):
        assert f"perception/shipped/{shipped.parent.name}/config.json" in names
        assert f"perception/shipped/{shipped.parent.name}/checkpoint.pt" in names
    for pkg in _packages_on_disk():
        assert pkg.replace(".", "/") + "/__init__.py" in names, pkg


def test_installed_wheel_works_outside_the_checkout(wheel: Path, tmp_path: Path) -> None:
    target = tmp_path / "site"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "--no-deps",
            "--no-compile",
            "-q",
            "--target",
            str(target),
            str(wheel),
        ],
        capture_output=True,
        text=True,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    code = (
        "import agrilogic, json, pathlib, sys\n"
        "from agrilogic.solver.ruleset import packaged_dir, RuleSet\n"
        "from agrilogic.ontology import Ontology\n"
        "assert pathlib.Path(agrilogic.__file__).resolve().is_relative_to(pathlib.Path(sys.argv[1]).resolve())\n"
        "assert pathlib.Path(str(packaged_dir())).resolve().is_relative_to(pathlib.Path(sys.argv[1]).resolve())\n"
        "print(json.dumps({'checks': len(RuleSet.load().checks()), 'classes': list(Ontology.load().classes)}))\n"
    )
    env = {**os.environ, "PYTHONPATH": str(target)}
    res = subprocess.run(
        [sys.executable, "-c", code, str(target)],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
        env=env,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    assert '"classes": ["fruit", "leaf", "stem", "pedicel"]' in res.stdout
