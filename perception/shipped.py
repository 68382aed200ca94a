"""The scene-graph models that ship inside the package, and where a model name points.

One model ships: ``sim-motifs``, trained only on the project's own simulated canopies
(``scripts/sim_dataset.py``), in ``perception/shipped/sim-motifs/``: ``checkpoint.pt`` (packed:
weights, the one binary the repository holds), ``config.json`` (the training run's config plus
the sha256 of ``checkpoint.pt``) and ``eval.json`` (the evaluation behind its BENCHMARKS.md
numbers). ``scripts/ship_model.py`` writes that folder from a training run.

:func:`resolve_model` is the one place that turns a ``--checkpoint`` / ``sgg:NAME`` into a
folder; it imports no torch, so the campaign can check its arguments before loading anything.
:func:`operating_tau_det` reads a model's own detection threshold (its operating point) from the
same ``config.json``; :func:`model_tau_det` is the threshold to use with it when none is given.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from agrilogic.errors import InputError
from agrilogic.gates import GateConfig

SHIPPED_DIR = Path(__file__).resolve().parent / "shipped"
#: The model ``agrilogic sgg predict`` and ``campaign --perception sgg`` use when none is named.
DEFAULT_MODEL = "sim-motifs"
CHECKPOINT, CONFIG, EVAL = "checkpoint.pt", "config.json", "eval.json"


def shipped_names() -> list[str]:
    """The names of the models inside the package (folders with a config)."""
    if not SHIPPED_DIR.is_dir():
        return []
    return sorted(p.name for p in SHIPPED_DIR.iterdir() if (p / CONFIG).is_file())


def cache_dir(name: str) -> Path:
    """``$AGRILOGIC_CACHE/models/NAME`` (default cache ``~/.cache/agrilogic``): trained runs."""
    return Path(os.environ.get("AGRILOGIC_CACHE", "~/.cache/agrilogic")).expanduser() / "models" / name


def sha256_of(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            digest.update(chunk)
    return digest.hexdigest()


def check_shipped(folder: Path) -> None:
    """A shipped model's ``checkpoint.pt`` must match the sha256 in its ``config.json``.

    Raises:
        InputError: the file is missing or its digest differs (a damaged or replaced file).
    """
    meta = json.loads((folder / CONFIG).read_text(encoding="utf-8"))
    want = meta.get("sha256")
    ckpt = folder / CHECKPOINT
    if not ckpt.is_file():
        raise InputError(str(ckpt), "the shipped model's weights are missing (reinstall agrilogic)")
    if want != sha256_of(ckpt):
        raise InputError(str(ckpt), f"sha256 differs from config.json's {want} (a damaged or replaced file)")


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
    return GateConfig().tau_det if tau is None else tau


def resolve_model(spec: str | None) -> Path:
    """The model folder (or ``.pt`` file) ``spec`` names.

    In order: None -> the shipped :data:`DEFAULT_MODEL`; an existing path; a shipped model's
    name; a training run's name under the model cache (``cache_dir``).

    Raises:
        InputError: one line, when nothing by that name exists or the folder has no model in it.
    """
    name = DEFAULT_MODEL if spec is None else spec
    p = Path(name).expanduser()
    if not p.exists():
        shipped = SHIPPED_DIR / name
        if (shipped / CONFIG).is_file():
            check_shipped(shipped)
            return shipped
        d = cache_dir(name)
        if not d.exists():
            known = ", ".join(shipped_names()) or "none"
            raise InputError(name, f"no model folder here, no shipped model of that name (shipped: {known}) "
                                   f"and no training run at {d} (train one with 'agrilogic sgg train')")
        p = d
    folder = p if p.is_dir() else p.parent
    if not (folder / CONFIG).is_file():
        raise InputError(name, f"not a model folder (no {CONFIG}); train one with 'agrilogic sgg train'")
    if p.is_dir() and not (folder / CHECKPOINT).is_file():
        raise InputError(name, f"the model folder has no {CHECKPOINT} (training not finished?)")
    return p
