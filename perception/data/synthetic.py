"""Tiny drawn canopies with exact ground truth, for tests, benchmarks and smoke training.

Not the MuJoCo greenhouse (``agrilogic.sim``): a 2-D sketch drawn with PIL in milliseconds
and no extra dependency. Stems are vertical bars, pedicels short lines from a stem, fruits
discs (red, green or yellow) at the pedicels' ends, leaves ellipses hung from a stem; they
are painted in that order, so leaves lie over fruits and fruits over stems.

Ground truth follows the sim's conventions (``docs/sim.md``): boxes from the visible masks;
``<i attached_to j>`` along the plant tree (fruit -> pedicel -> stem, leaf -> stem);
``<i occluded j>`` when j covers at least 10 % of i's full mask; ``<i in_front_of j>`` when i
is painted over j somewhere (4 px or more); ``<i near j>`` (both ways) between fruits and
leaves whose boxes lie within ``near_px`` of each other without being attached.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, TypedDict

import numpy as np
from PIL import Image, ImageDraw

_COLOURS = {"red": (205, 35, 30), "green": (95, 175, 55), "yellow": (225, 195, 45)}
_STEM, _PEDICEL, _LEAF = (120, 110, 60), (90, 140, 60), (35, 105, 40)


@dataclass(frozen=True)
class CanopySpec:
    """Sizes of a drawn canopy (pixels) and how much of each organ to draw."""

    width: int = 160
    height: int = 120
    stems: tuple[int, int] = (1, 2)
    fruits_per_stem: tuple[int, int] = (1, 3)
    leaves_per_stem: tuple[int, int] = (1, 2)
    occluded_min_fraction: float = 0.10
    in_front_min_px: int = 4
    min_visible_px: int = 12
    near_px: float = 6.0


class _Part(TypedDict):
    """One painted part: its class, pixel mask, colour, parent part and attribute token."""

    cls: str
    mask: np.ndarray
    rgb: tuple[int, int, int]
    parent: int | None
    attr: str | None


#: One drawn object of the scene's JSON.
_DrawnObject = TypedDict("_DrawnObject", {"id": int, "class": str, "bbox": list[int], "score": float,
                                          "attributes": list[str]})


class _Paint(Protocol):
    """Paints one part (value 1) on a mask's drawing context."""

    def __call__(self, draw: ImageDraw.ImageDraw, /) -> None: ...


def _mask(size: tuple[int, int], draw: _Paint) -> np.ndarray:
    img = Image.new("L", size, 0)
    draw(ImageDraw.Draw(img))
    return np.asarray(img) > 0


def draw_canopy(seed: int, spec: CanopySpec | None = None) -> tuple[Image.Image, dict[str, object]]:
    """One canopy image (RGB) and its ground-truth scene in the core format (no ``image`` key)."""
    spec = spec or CanopySpec()
    rng = np.random.default_rng(seed)
    w, h = spec.width, spec.height
    parts: list[_Part] = []  # painting order

    def add(cls: str, mask: np.ndarray, colour: tuple[int, int, int], parent: int | None,
            attr: str | None = None) -> int:
        parts.append({"cls": cls, "mask": mask, "rgb": colour, "parent": parent, "attr": attr})
        return len(parts) - 1

    n_stems = int(rng.integers(spec.stems[0], spec.stems[1] + 1))
    xs = np.sort(rng.uniform(0.2 * w, 0.8 * w, n_stems))
    fruits: list[tuple[float, float, float, int]] = []
    leaves: list[tuple[float, float, int]] = []
    for x in xs:
        sw = max(2.0, 0.03 * w)
        stem = add("stem", _mask((w, h), lambda d, x=x, sw=sw: d.rectangle([x - sw / 2, 0, x + sw / 2, h - 1], fill=1)),
                   _STEM, None)
        for _ in range(int(rng.integers(spec.fruits_per_stem[0], spec.fruits_per_stem[1] + 1))):
            side = rng.choice([-1.0, 1.0])
            y0 = rng.uniform(0.2 * h, 0.8 * h)
            r = rng.uniform(0.06, 0.1) * h
            fx, fy = x + side * rng.uniform(0.08, 0.16) * w, y0 + rng.uniform(0.05, 0.12) * h
            ped = add("pedicel", _mask((w, h), lambda d, a=(x, y0, fx, fy - r): d.line(a, fill=1, width=2)),
                      _PEDICEL, stem)
            fruits.append((fx, fy, r, ped))
        for _ in range(int(rng.integers(spec.leaves_per_stem[0], spec.leaves_per_stem[1] + 1))):
            leaves.append((x, rng.uniform(0.15 * h, 0.85 * h), stem))
    for fx, fy, r, ped in fruits:
        colour = str(rng.choice(list(_COLOURS)))
        add("fruit", _mask((w, h), lambda d, c=(fx - r, fy - r, fx + r, fy + r): d.ellipse(c, fill=1)),
            _COLOURS[colour], ped, colour)
    for x, y, stem in leaves:
        lw, lh = rng.uniform(0.15, 0.28) * w, rng.uniform(0.08, 0.14) * h
        cx = x + rng.choice([-1.0, 1.0]) * lw * 0.55
        add("leaf", _mask((w, h), lambda d, c=(cx - lw / 2, y - lh / 2, cx + lw / 2, y + lh / 2): d.ellipse(c, fill=1)),
            _LEAF, stem)
    return _render(parts, spec, rng, seed)


def _render(parts: list[_Part], spec: CanopySpec, rng: np.random.Generator,
            seed: int) -> tuple[Image.Image, dict[str, object]]:
    w, h = spec.width, spec.height
    rgb = np.full((h, w, 3), (70, 65, 55), dtype=np.float64) + rng.normal(0, 8, (h, w, 3))
    owner = np.full((h, w), -1, dtype=np.int64)
    for k, p in enumerate(parts):
        rgb[p["mask"]] = np.asarray(p["rgb"], dtype=np.float64) + rng.normal(0, 10, (int(p["mask"].sum()), 3))
        owner[p["mask"]] = k
    visible = [owner == k for k in range(len(parts))]
    keep = [k for k in range(len(parts)) if visible[k].sum() >= spec.min_visible_px]
    ids = {k: n + 1 for n, k in enumerate(keep)}
    objects = []
    for k in keep:
        ys, xs = np.nonzero(visible[k])
        attr = parts[k]["attr"]
        obj: _DrawnObject = {"id": ids[k], "class": parts[k]["cls"],
                             "bbox": [int(xs.min()), int(ys.min()), int(xs.max()) + 1, int(ys.max()) + 1],
                             "score": 1.0, "attributes": [attr] if attr else []}
        objects.append(obj)
    rels: set[tuple[int, str, int]] = set()
    for i in keep:
        full = parts[i]["mask"]
        parent = parts[i]["parent"]
        if parent is not None and parent in ids:
            rels.add((ids[i], "attached_to", ids[parent]))
        for j in keep:
            if j == i:
                continue
            shown = int(np.sum(full & (owner == j)))
            if j > i and shown >= spec.occluded_min_fraction * full.sum():
                rels.add((ids[i], "occluded", ids[j]))
            if j < i and int(np.sum(full & parts[j]["mask"])) >= spec.in_front_min_px:
                rels.add((ids[i], "in_front_of", ids[j]))
    boxes = {o["id"]: o["bbox"] for o in objects}
    kinds = {o["id"]: o["class"] for o in objects}
    for a in boxes:
        for b in boxes:
            close = a < b and {kinds[a], kinds[b]} <= {"fruit", "leaf"} and _gap(boxes[a], boxes[b]) <= spec.near_px
            if close and not any((x, "attached_to", y) in rels for x, y in ((a, b), (b, a))):
                rels.update({(a, "near", b), (b, "near", a)})
    relations = [{"subject": s, "predicate": p, "object": o, "score": 1.0} for s, p, o in sorted(rels)]
    scene = {"scene_id": f"drawn-{seed:06d}", "width": w, "height": h, "objects": objects, "relations": relations}
    return Image.fromarray(np.clip(rgb, 0, 255).astype(np.uint8)), scene


def _gap(a: list[int], b: list[int]) -> float:
    dx = max(0, max(a[0], b[0]) - min(a[2], b[2]))
    dy = max(0, max(a[1], b[1]) - min(a[3], b[3]))
    return float(max(dx, dy))


def write_canopies(out_dir: str | Path, seeds: range | list[int], spec: CanopySpec | None = None) -> list[Path]:
    """Write ``<scene_id>.png`` + ``<scene_id>.json`` (with its ``image`` key) per seed."""
    import json

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for seed in seeds:
        img, scene = draw_canopy(seed, spec)
        png = out / f"{scene['scene_id']}.png"
        img.save(png)
        scene = {"scene_id": scene["scene_id"], "image": png.name,
                 **{k: v for k, v in scene.items() if k != "scene_id"}}
        path = out / f"{scene['scene_id']}.json"
        path.write_text(json.dumps(scene, indent=1) + "\n", encoding="utf-8")
        paths.append(path)
    return paths
