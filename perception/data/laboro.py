"""The Laboro Tomato COCO export (real greenhouse photos): fruit boxes with a ripeness class.

Classes ``b_fully_ripened`` / ``b_half_ripened`` / ``b_green`` (and the small-tomato
``l_...`` variants of the original release) become ``fruit`` with colour red / yellow /
green (so Eq. 16 gives ripe / unripe / unripe). Category "Tomatos" is an unused placeholder
and is ignored. There are no leaves, stems, pedicels or relations: the set measures
detection and colour only.

The data are CC BY-NC-SA 4.0 and never copied into this repository: they are read from
``../shared/datasets/laboro_tomato_big/`` next to the checkout (:func:`default_root`).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace
from pathlib import Path
from types import MappingProxyType

from agrilogic.errors import InputError
from agrilogic.scene import Scene
from perception.data.coco import read_coco, write_coco

CLASS_MAP: dict[str, tuple[str, str | None]] = {
    "b_fully_ripened": ("fruit", "red"), "b_half_ripened": ("fruit", "yellow"), "b_green": ("fruit", "green"),
    "l_fully_ripened": ("fruit", "red"), "l_half_ripened": ("fruit", "yellow"), "l_green": ("fruit", "green"),
}
PLACEHOLDERS = ("Tomatos",)
SPLITS = {"train": "train", "val": "valid", "valid": "valid", "test": "valid"}


def default_root() -> Path:
    """``<repo>/../shared/datasets/laboro_tomato_big`` (may not exist)."""
    return Path(__file__).resolve().parents[2].parent / "shared" / "datasets" / "laboro_tomato_big"


def read_laboro(root: str | Path | None = None, split: str = "train",
                dropped: dict[str, int] | None = None) -> list[Scene]:
    """Scenes of one split (``train`` or ``valid``; ``val``/``test`` read ``valid``).

    Each scene's ``image`` is the photo's absolute path. ``dropped``: as :func:`~perception.data.coco.read_coco`.

    Raises:
        InputError: the folder or its annotation file is missing, or the split is unknown.
    """
    base = Path(root) if root else default_root()
    if split not in SPLITS:
        raise InputError("laboro", f"unknown split {split!r} (expected train or valid)")
    ann = base / "annotations" / f"{SPLITS[split]}.json"
    if not ann.exists():
        raise InputError(str(ann), "Laboro Tomato annotations not found (see docs/perception.md)")
    scenes = read_coco(ann, category_map=CLASS_MAP, ignore_categories=PLACEHOLDERS, dropped=dropped)
    images = base / SPLITS[split]
    out = []
    for s in scenes:
        extras = dict(s.extras)
        extras["image"] = str(images / str(extras.get("image", "")))
        out.append(replace(s, extras=MappingProxyType(extras)))
    return out


def write_laboro(scenes: Iterable[Scene], instances: str | Path) -> Path:
    """Write fruit scenes back as a Laboro-style COCO file (category by colour)."""
    cats: dict[tuple[str, str | None], str] = {(c, col): name for name, (c, col) in CLASS_MAP.items()
                                               if name.startswith("b_")}
    return write_coco(scenes, instances, categories=cats)
