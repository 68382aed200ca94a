"""The scene-graph models that ship inside the package, and where a model name points.

One model ships: ``sim-motifs``, trained only on the project's own simulated canopies
(``scripts/sim_dataset.py``), in ``perception/shipped/sim-motifs/``: ``checkpoint.pt`` (packed:
weights, the one binary the repository holds), ``config.json`` (the training run's config) and
``eval.json`` (the evaluation behind its BENCHMARKS.md numbers). ``scripts/ship_model.py`` writes
that folder from a training run. The sha256 of its ``checkpoint.pt`` and ``config.json`` is
:data:`SHIPPED_SHA256`, here in the code rather than in the folder, so replacing the files (and
any digest beside them) does not pass (:mod:`perception.digest`).

:func:`resolve_model` is the one place that turns a ``--checkpoint`` / ``sgg:NAME`` into a
folder, and it checks the folder's digests whichever way the model is named (a shipped name, a
run name in the model cache, a path); it imports no torch, so the campaign can check its
arguments before loading anything.
:func:`operating_tau_det` reads a model's own detection threshold (its operating point) from the
same ``config.json``; :func:`model_tau_det` is the threshold to use with it when none is given.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from collections.abc import Mapping
from pathlib import Path

from agrilogic.errors import InputError
from agrilogic.gates import AdmissionConfig
from perception.digest import DIGEST, ModelFileError, read_digest, verify_files

SHIPPED_DIR = Path(__file__).resolve().parent / "shipped"
#: The model ``agrilogic sgg predict`` and ``campaign --perception sgg`` use when none is named.
DEFAULT_MODEL = "sim-motifs"
CHECKPOINT, CONFIG, EVAL = "checkpoint.pt", "config.json", "eval.json"
#: The sha256 of every shipped model's files (``scripts/ship_model.py`` prints the entry to put here).
SHIPPED_SHA256: Mapping[str, Mapping[str, str]] = {
    "sim-motifs": {
        CHECKPOINT: "b831be6641b6d576ca2a9365a180c818271bd2554ac1cc5c5f6cb4854d3163eb",
        CONFIG: "e113f14a7d72b7583059e5087a134c133c56219cfde0cfdc49ecec2b95f7f2aa",
    },
}
#: A training run's name: one folder name under the model cache (no separator, no ``..``).
RUN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}")


def shipped_names() -> list[str]:
    """The names of the models inside the package (folders with a config)."""
    if not SHIPPED_DIR.is_dir():
        return []
    return sorted(p.name for p in SHIPPED_DIR.iterdir() if (p / CONFIG).is_file())


def check_run_name(name: str, where: str = "--name") -> str:
    """``name`` when it is one folder name (letters, digits, ``.``, ``_``, ``-``; at most 100), so
    that ``cache_dir(name)`` stays inside the model cache.

    Raises:
        InputError: a path separator, ``..``, a leading dot or dash, or another character.
    """
    if not RUN_NAME.fullmatch(name) or ".." in name:
        raise InputError(where, f"{name[:80]!r} is not a run name (letters, digits, '.', '_', '-'; at most 100, "
                                "no '..'): it names a folder inside the model cache; give --out DIR for elsewhere")
    return name


def cache_dir(name: str) -> Path:
    """``$AGRILOGIC_CACHE/models/NAME`` (default cache ``~/.cache/agrilogic``): trained runs.

    Raises:
        InputError: ``name`` is not a run name (:func:`check_run_name`).
    """
    check_run_name(name, "model name")
    return Path(os.environ.get("AGRILOGIC_CACHE", "~/.cache/agrilogic")).expanduser() / "models" / name


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def shipped_name(folder: Path) -> str | None:
    """The shipped model's name when ``folder`` is (a link to) one of the package's folders."""
    try:
        real = folder.resolve()
    except (OSError, RuntimeError):
        return None
    return real.name if real.parent == SHIPPED_DIR.resolve() and real.name in SHIPPED_SHA256 else None


def expected_digests(folder: Path) -> Mapping[str, str]:
    """The sha256 ``folder``'s files must have: the code's for a shipped model, else its ``digest.json``.

    Raises:
        ModelFileError: a folder with no (or a malformed) ``digest.json``.
    """
    name = shipped_name(folder)
    return SHIPPED_SHA256[name] if name is not None else read_digest(folder)


def check_shipped(folder: Path, name: str | None = None) -> None:
    """A shipped model's ``checkpoint.pt`` and ``config.json`` must match :data:`SHIPPED_SHA256`.

    Args:
        name: the shipped model whose digests apply (default: the folder's name).

    Raises:
        InputError: a file is missing or its digest differs (a damaged or replaced file).
    """
    key = name or folder.name
    if key not in SHIPPED_SHA256:
        raise ModelFileError(str(folder), f"no shipped model is called {key!r}")
    if not (folder / CHECKPOINT).is_file():
        raise ModelFileError(str(folder / CHECKPOINT), "the shipped model's weights are missing (reinstall agrilogic)")
    verify_files(folder, SHIPPED_SHA256[key])


def verify_model_folder(folder: Path) -> None:
    """``folder``'s weights and configuration match their digests (:func:`expected_digests`).

    Raises:
        ModelFileError: no digest, or a file that differs from it.
    """
    verify_files(folder, expected_digests(folder))


def operating_tau_det(model: Path) -> float | None:
    """The admission gate's tau_det chosen for this model (``config.json``: ``operating_point``).

    The paper's Table 1 gives tau_det = 0.05 for its own detector; a detector's scores are
    calibrated its own way, so a model may carry the threshold chosen for it on validation trials
    (docs/perception.md, "The operating point"). None: the model names none (use Table 1's).

    Raises:
        InputError: the operating point is not a number in [0, 1].
    """
    folder = model if model.is_dir() else model.parent
    try:
        meta = json.loads((folder / CONFIG).read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError):
        return None
    point = meta.get("operating_point") if isinstance(meta, dict) else None
    if not isinstance(point, dict) or "tau_det" not in point:
        return None
    tau = point["tau_det"]
    if isinstance(tau, bool) or not isinstance(tau, (int, float)) or not 0.0 <= tau <= 1.0:
        raise InputError(str(folder / CONFIG), f"operating_point.tau_det must be a number in [0, 1], got {tau!r}")
    return float(tau)


def model_tau_det(model: Path) -> float:
    """The model's operating point (:func:`operating_tau_det`), else Table 1's tau_det (0.05)."""
    tau = operating_tau_det(model)
    return AdmissionConfig().tau_det if tau is None else tau


def resolve_model(spec: str | None) -> Path:
    """The model folder ``spec`` names, its weights and configuration checked against their digests.

    In order: None -> the shipped :data:`DEFAULT_MODEL`; an existing path (a folder, or its
    ``checkpoint.pt``); a shipped model's name; a training run's name under the model cache
    (``cache_dir``). Whichever way it is named, :func:`verify_model_folder` checks it.

    Raises:
        InputError: one line, when nothing by that name exists, the folder has no model in it, or a
            file differs from its digest (or the folder has none).
    """
    name = DEFAULT_MODEL if spec is None else spec
    p = Path(name).expanduser()
    if not p.exists():
        shipped = SHIPPED_DIR / name
        if name in SHIPPED_SHA256 and (shipped / CONFIG).is_file():
            check_shipped(shipped)
            return shipped
        if not RUN_NAME.fullmatch(name) or ".." in name:
            raise InputError(name, "no model folder at this path (and it is not a model's name)")
        d = cache_dir(name)
        if not d.exists():
            known = ", ".join(shipped_names()) or "none"
            raise InputError(name, f"no model folder here, no shipped model of that name (shipped: {known}) "
                                   f"and no training run at {d} (train one with 'agrilogic sgg train')")
        p = d
    if p.is_file() and p.name != CHECKPOINT:
        raise InputError(name, f"name the model folder (or its {CHECKPOINT}); a file of other weights goes in "
                               "--weights")
    folder = p if p.is_dir() else p.parent
    if not (folder / CONFIG).is_file():
        raise InputError(name, f"not a model folder (no {CONFIG}); train one with 'agrilogic sgg train'")
    if p.is_dir() and not (folder / CHECKPOINT).is_file():
        raise InputError(name, f"the model folder has no {CHECKPOINT} (training not finished?)")
    verify_model_folder(folder)
    return p


__all__ = ["CHECKPOINT", "CONFIG", "DEFAULT_MODEL", "DIGEST", "EVAL", "SHIPPED_DIR", "SHIPPED_SHA256",
           "cache_dir", "check_run_name", "check_shipped", "expected_digests", "model_tau_det", "operating_tau_det",
           "resolve_model", "sha256_of", "shipped_name", "shipped_names", "verify_model_folder"]
