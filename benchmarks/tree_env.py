"""Run the project of one source tree (a ``git worktree`` of any commit, or a folder) with the one
``.venv`` interpreter: ``PYTHONPATH=<tree>``, and its data packages from that tree too.

``PYTHONPATH`` alone is not enough with the editable install: ``agrilogic.asp`` and
``agrilogic.ontology_data`` are mapped by ``package-dir`` in pyproject.toml (``asp/``, ``ontology/``
at the repository root), so the tree's ``agrilogic/`` has no ``asp`` folder and the editable finder
hands out the *installed checkout's* rules. :func:`tree_env` therefore puts a ``sitecustomize``
before the tree on ``PYTHONPATH`` that maps each ``package-dir`` entry of the tree's own
pyproject.toml into the tree (also in worker processes, which inherit the environment), and
:func:`check_tree` asks the interpreter where every package really came from.
"""

from __future__ import annotations

import json
import os
import subprocess
import tomllib
from collections.abc import Mapping
from pathlib import Path

#: Environment variable carrying the package -> folder mapping to the sitecustomize below.
DIRS_VAR = "PIPELINE_SWEEP_PACKAGE_DIRS"

#: Packages whose origin :func:`check_tree` checks, besides the package-dir ones.
TOP_PACKAGES = ("agrilogic", "motion", "perception")

SITECUSTOMIZE = f'''"""Written by benchmarks/tree_env.py: map package-dir packages into the tree under test."""
import os
import sys

_RAW = os.environ.get("{DIRS_VAR}")
if _RAW:
    import importlib.machinery
    import importlib.util
    import json

    _DIRS = json.loads(_RAW)

    class _TreeFinder:
        @classmethod
        def find_spec(cls, fullname, path=None, target=None):
            root = _DIRS.get(fullname)
            if root is None:
                return None
            init = os.path.join(root, "__init__.py")
            if os.path.isfile(init):
                return importlib.util.spec_from_file_location(fullname, init, submodule_search_locations=[root])
            spec = importlib.machinery.ModuleSpec(fullname, None, is_package=True)
            spec.submodule_search_locations = [root]
            return spec

    sys.meta_path.insert(0, _TreeFinder)
'''

PROBE = """
import importlib, importlib.resources, json, sys
out = {}
for name in sys.argv[1:]:
    try:
        mod = importlib.import_module(name)
        out[name] = getattr(mod, "__file__", None) or str(importlib.resources.files(name))
    except Exception as exc:
        out[name] = "ERROR " + type(exc).__name__ + ": " + str(exc)
print(json.dumps(out))
"""


class TreeError(Exception):
    """A tree that cannot be run, or whose packages load from somewhere else."""


def package_dirs(pyproject_text: str, tree: Path) -> dict[str, str]:
    """``[tool.setuptools] package-dir`` of a pyproject.toml, each folder made absolute under ``tree``
    (the root entry ``""`` is left out: the tree itself is on ``PYTHONPATH``)."""
    data = tomllib.loads(pyproject_text)
    dirs = data.get("tool", {}).get("setuptools", {}).get("package-dir", {})
    return {name: str((tree / rel).resolve()) for name, rel in dirs.items() if name}


def write_boot(folder: Path) -> Path:
    """Write the mapping ``sitecustomize.py`` into ``folder`` (created); returns ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "sitecustomize.py").write_text(SITECUSTOMIZE, encoding="utf-8")
    return folder


def tree_dirs(tree: Path) -> dict[str, str]:
    """:func:`package_dirs` of the tree's own pyproject.toml (none when it has none)."""
    pyproject = tree / "pyproject.toml"
    return package_dirs(pyproject.read_text(encoding="utf-8"), tree) if pyproject.is_file() else {}


def tree_env(tree: Path, boot: Path, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment that runs ``tree``'s code: ``PYTHONPATH=<boot>:<tree>`` and the package-dir map."""
    env = dict(os.environ if base is None else base)
    dirs = tree_dirs(tree)
    env["PYTHONPATH"] = os.pathsep.join([str(boot), str(tree.resolve())])
    env[DIRS_VAR] = json.dumps(dirs)
    env.setdefault("MUJOCO_GL", "egl")
    return env


def check_tree(python: str, tree: Path, env: Mapping[str, str], cwd: Path) -> dict[str, str]:
    """Where each package of :data:`TOP_PACKAGES` and of the tree's package-dir (its pyproject.toml)
    loads from, run with ``env``.

    Raises:
        TreeError: the probe failed, or a package loads from outside ``tree``.
    """
    names = list(TOP_PACKAGES) + sorted(tree_dirs(tree))
    proc = subprocess.run([python, "-c", PROBE, *names], env=dict(env), cwd=cwd,
                          capture_output=True, text=True, timeout=120, check=False)
    if proc.returncode != 0:
        raise TreeError(f"{tree}: the import probe failed: {proc.stderr.strip()[-500:]}")
    origins: dict[str, str] = json.loads(proc.stdout)
    root = tree.resolve()
    for name, origin in origins.items():
        if origin.startswith("ERROR") or not Path(origin).resolve().is_relative_to(root):
            raise TreeError(f"{tree}: {name} loads from {origin}, not from the tree")
    return origins
