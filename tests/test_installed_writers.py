"""Nothing writes into the installed package (issue #29, item 2).

The package is installed non-editable (``pip install --no-deps --target``, from a copy of the
checkout) and every writer runs with its default paths from an empty temporary directory: the
outputs land there, and no file of the installed package is added, changed or removed. Python's
own bytecode cache is turned off (``PYTHONDONTWRITEBYTECODE``): it is the interpreter's, not ours.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "agrilogic", "motion", "perception", "asp", "ontology")


def _snapshot(folder: Path) -> dict[str, tuple[int, int]]:
    """Every file under ``folder``: relative path -> (size, mtime in ns)."""
    return {p.relative_to(folder).as_posix(): (p.stat().st_size, p.stat().st_mtime_ns)
            for p in sorted(folder.rglob("*")) if p.is_file() or p.is_symlink()}


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    if importlib.util.find_spec("setuptools") is None:
        pytest.skip("setuptools is not installed in this environment")
    work = tmp_path_factory.mktemp("install")
    src = work / "src"
    src.mkdir()
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info", "*.pyc", "build", "dist")
    for name in SOURCES:
        if (ROOT / name).is_dir():
            shutil.copytree(ROOT / name, src / name, ignore=ignore)
        elif (ROOT / name).is_file():
            shutil.copy2(ROOT / name, src / name)
    target = work / "site"
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-build-isolation",
                           "--no-compile", "--no-cache-dir", "-q", "--target", str(target), str(src)],
                          capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr
    return target


def _run(site: Path, cwd: Path, *argv: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(site), "PYTHONDONTWRITEBYTECODE": "1",
           "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    return subprocess.run([sys.executable, *argv], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=300, check=False)


def test_writers_default_to_the_current_directory_never_the_package(site: Path, tmp_path: Path) -> None:
    where = _run(site, tmp_path, "-c", "import agrilogic, perception; print(agrilogic.__file__, perception.__file__)")
    assert where.returncode == 0, where.stderr
    assert all(Path(f).resolve().is_relative_to(site.resolve()) for f in where.stdout.split()), where.stdout
    before = _snapshot(site)
    table = tmp_path / "inputs" / "trials.csv"
    table.parent.mkdir()
    shutil.copy2(ROOT / "examples" / "trials_paper.csv", table)
    cli = ("-m", "agrilogic")
    tiny = ("--width", "160", "--height", "90", "--arms", "proxy")

    # report --table: ./TABLE_STEM-report, not beside the table
    r = _run(site, tmp_path, *cli, "report", "--table", "inputs/trials.csv", "--no-plots")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "trials-report" / "report.md").is_file()
    assert sorted(p.name for p in table.parent.iterdir()) == ["trials.csv"]
    # campaign, its report and replay: under the run folder the user named (relative to the cwd)
    r = _run(site, tmp_path, *cli, "campaign", "--trials", "1", "--planner", "rules", *tiny, "--out", "run",
             "--no-progress")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "run" / "trials.jsonl").is_file()
    r = _run(site, tmp_path, *cli, "report", "run", "--no-plots")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "run" / "report" / "report.md").is_file()
    # results: nothing ran here, so --no-run writes nothing; a quick row writes under ./runs
    r = _run(site, tmp_path, *cli, "results", "--no-run")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "RESULTS.md").exists()
    r = _run(site, tmp_path, *cli, "results", "--quick", "--only", "rules-gt", "--trials", "1", *tiny, "--no-replay")
    assert r.returncode == 0, r.stdout + r.stderr
    assert (tmp_path / "runs" / "results" / "quick" / "RESULTS.md").is_file()
    assert (tmp_path / "runs" / "results" / "quick" / "rules-asp_gt" / "trials.jsonl").is_file()

    after = _snapshot(site)
    assert sorted(set(after) - set(before)) == [], "written into the installed package"
    assert sorted(set(before) - set(after)) == [], "removed from the installed package"
    assert [k for k in before if before[k] != after[k]] == [], "changed in the installed package"
