"""Datasets for training and evaluation: (image, ground-truth scene) samples, split by scene.

:func:`load_samples` reads any of the supported sources (``format="auto"`` guesses):

* ``scenes``: a folder of core scene JSONs with an ``image`` key (relative to the JSON), or
  of simulator bundles (``*/scene.json`` + ``*/rgb.png``, see docs/sim.md);
* ``coco``: a COCO instances file (relationships from ``relationships_dir`` if given);
* ``vg``: a VG-SGG.h5 folder (images ``<images_dir>/<image_id>.jpg`` or by ``file_name``);
* ``laboro``: the Laboro Tomato folder (its own train / valid split).

:func:`split_by_scene` assigns train/val/test from a hash of the scene id (stable under
adding or removing other scenes), 0.6 / 0.2 / 0.2 by default like the paper's 120/40/40.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

from agrilogic.errors import InputError
from agrilogic.scene import Scene, load_scene
from perception.data.coco import read_coco
from perception.data.laboro import read_laboro
from perception.data.vgh5 import read_vg

FORMATS = ("auto", "scenes", "coco", "vg", "laboro")
SPLITS = ("train", "val", "test")


@dataclass(frozen=True)
class Sample:
    """One training/evaluation image: its file and its ground-truth scene."""

    image: Path
    scene: Scene


def _scene_dir(root: Path) -> list[Sample]:
    out = []
    bundles = sorted(root.glob("*/scene.json"))
    for path in bundles:
        out.append(Sample(path.parent / "rgb.png", load_scene(path)))
    if not bundles:
        for path in sorted(root.glob("*.json")):
            scene = load_scene(path)
            if "image" not in scene.extras:
                raise InputError(str(path), "a training scene needs an 'image' key (path to its photo)")
            out.append(Sample(path.parent / str(scene.extras["image"]), scene))
    return out


def detect_format(path: Path) -> str:
    if path.is_file() and path.suffix == ".json":
        return "coco"
    if (path / "VG-SGG.h5").exists():
        return "vg"
    if (path / "annotations" / "train.json").exists() and (path / "train").is_dir():
        return "laboro"
    if path.is_dir():
        return "scenes"
    raise InputError(str(path), "no dataset here (expected a folder of scenes, a COCO file, a VG folder "
                                "or the Laboro Tomato folder)")


def load_samples(path: str | Path, fmt: str = "auto", split: str | None = None,
                 images_dir: str | Path | None = None, relationships_dir: str | Path | None = None,
                 seed: int = 0, dropped: dict[str, int] | None = None) -> list[Sample]:
    """Samples of one split (or all, ``split=None``) of a dataset.

    ``dropped`` (COCO, Laboro): filled with the counts of annotations not taken as objects, by reason.

    Raises:
        InputError: unknown format or split, unreadable data, a missing image.
    """
    p = Path(path)
    if fmt not in FORMATS:
        raise InputError("data format", f"unknown format {fmt!r} (expected one of: {', '.join(FORMATS)})")
    if split is not None and split not in SPLITS:
        raise InputError("split", f"unknown split {split!r} (expected one of: {', '.join(SPLITS)})")
    fmt = detect_format(p) if fmt == "auto" else fmt
    if fmt == "laboro":
        parts = [split] if split else ["train", "valid"]
        return [Sample(Path(str(s.extras["image"])), s) for sp in parts
                for s in read_laboro(p, sp, dropped=dropped)]
    if fmt == "coco":
        base = Path(images_dir) if images_dir else p.parent
        samples = [Sample(base / str(s.extras["image"]), s) for s in read_coco(p, relationships_dir,
                                                                                     dropped=dropped)]
    elif fmt == "vg":
        base = Path(images_dir) if images_dir else p / "VG_100K"
        samples = []
        for n, s in enumerate(read_vg(p)):
            by_id = base / f"{n}.jpg"
            samples.append(Sample(by_id if by_id.exists() else base / str(s.extras.get("image", "")), s))
    else:
        samples = _scene_dir(p)
    if split is None:
        return samples
    return split_by_scene(samples, seed=seed)[split]


def _unit(scene_id: str, seed: int) -> float:
    digest = hashlib.sha1(f"{seed}:{scene_id}".encode()).digest()
    return int.from_bytes(digest[:8], "big") / 2.0**64


def split_by_scene(samples: list[Sample], fractions: tuple[float, float, float] = (0.6, 0.2, 0.2),
                   seed: int = 0) -> dict[str, list[Sample]]:
    """Deterministic train/val/test split by scene id (a scene's frames never straddle splits).

    A scene's ``split`` key (written by the VG exporter, for instance) wins over the hash.
    """
    total = sum(fractions)
    cut1, cut2 = fractions[0] / total, (fractions[0] + fractions[1]) / total
    out: dict[str, list[Sample]] = {s: [] for s in SPLITS}
    for sample in samples:
        given = sample.scene.extras.get("split")
        if given in SPLITS:
            out[str(given)].append(sample)
            continue
        u = _unit(sample.scene.scene_id, seed)
        out["train" if u < cut1 else "val" if u < cut2 else "test"].append(sample)
    return out
