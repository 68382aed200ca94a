"""COCO instances (+ optional relationships) <-> core scenes.

The seed paper's public annotation tool (SGG_VLM ``sgg_annotation_tool``) reads a COCO
instances file and writes one JSON per image, named after the image's stem, whose
``relationships`` are ``[subject_id, object_id, "predicate"]`` with COCO annotation ids and
free-text predicates ("attached to"); object attributes sit on the annotations as a dict
(``{"color": "green"}``), a list or a string. :func:`read_coco` turns that into core scenes
(object ids = annotation ids); :func:`write_coco` writes the same layout back.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any, TypedDict, TypeGuard

from agrilogic.errors import InputError
from agrilogic.ontology import Ontology
from agrilogic.scene import Scene, read_json, scene_from_json
from perception.data.vocab_map import map_category, normalise_predicate

CategoryMap = Mapping[str, tuple[str, str | None]]
#: The keys :func:`_category_of` reads of a scene's object (its JSON, :meth:`agrilogic.scene.Scene.to_json`).
_CocoObject = TypedDict("_CocoObject", {"class": str, "attributes": list[str]})


def _attr_tokens(value: object, onto: Ontology) -> list[str]:
    """Ontology input tokens (colours, ripeness) found in a tool's attribute value."""
    allowed = set(onto.input_attribute_tokens)
    found: list[str] = []
    if isinstance(value, Mapping):
        items: Iterable[object] = [v if isinstance(v, str) else k for k, v in value.items() if v]
    elif isinstance(value, list):
        items = value
    elif isinstance(value, str):
        items = [value]
    else:
        items = []
    for item in items:
        tok = str(item).strip().lower()
        if tok in allowed and tok not in found:
            found.append(tok)
    return found


def _number(value: object) -> TypeGuard[int | float]:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def _box(ann: Mapping[str, object], where: str) -> list[float] | None:
    """[x1, y1, x2, y2] from ``bbox`` ([x, y, w, h]) or else the polygon ``segmentation``.

    None: an empty box (w or h <= 0) and no polygon of positive extent (the caller counts it).

    Raises:
        InputError: ``bbox`` or ``segmentation`` of the wrong type (not numbers).
    """
    bbox = ann.get("bbox")
    if bbox is not None:
        if not isinstance(bbox, list) or len(bbox) != 4 or not all(_number(v) for v in bbox):
            raise InputError(where, f"bbox must be [x, y, width, height] (4 finite numbers), got {str(bbox)[:60]}")
        x, y, w, h = (float(v) for v in bbox)
        if w > 0 and h > 0:
            return [x, y, x + w, y + h]
    pts: list[float] = []
    stack = [ann.get("segmentation")]
    while stack:
        item = stack.pop()
        if isinstance(item, list):
            stack.extend(item)
        elif _number(item):
            pts.append(float(item))
        elif item is not None and not isinstance(item, dict):  # a dict is RLE: no polygon to take a box from
            raise InputError(where, f"segmentation must hold polygons of numbers, got {str(item)[:40]!r}")
    if len(pts) >= 6:
        xs, ys = pts[0::2], pts[1::2]
        if max(xs) > min(xs) and max(ys) > min(ys):
            return [min(xs), min(ys), max(xs), max(ys)]
    return None


def _flag(ann: Mapping[str, object], key: str, where: str) -> bool:
    value = ann.get(key, 0)
    if value in (0, 1, False, True) and not isinstance(value, float):
        return bool(value)
    raise InputError(where, f"{key} must be 0 or 1, got {str(value)[:40]!r}")


def _records(raw: Mapping[str, object], key: str, path: Path) -> list[Mapping[str, Any]]:
    items = raw.get(key, [])
    if not isinstance(items, list):
        raise InputError(f"{path}: {key}", f"must be a list, got {type(items).__name__}")
    for k, item in enumerate(items):
        if not isinstance(item, dict):
            raise InputError(f"{path}: {key}[{k}]", f"must be an object, got {type(item).__name__}")
    return items


def _key(value: object, where: str) -> int | str:
    """An id or image_id: an integer or a string (COCO's are integers)."""
    if isinstance(value, int | str) and not isinstance(value, bool):
        return value
    raise InputError(where, f"an id must be an integer or a string, got {str(value)[:40]!r}")


def _relationships(path: Path) -> list[tuple[int | str, int | str, str]]:
    if not path.exists():
        return []
    raw = read_json(path, "relationships file")
    out = []
    for k, entry in enumerate(raw.get("relationships", []) if isinstance(raw, dict) else []):
        if isinstance(entry, list) and len(entry) >= 3:
            s, o, p = entry[:3]
        elif isinstance(entry, dict):
            s = entry.get("subject_id", entry.get("subject"))
            o = entry.get("object_id", entry.get("object"))
            p = entry.get("predicate", entry.get("relationship"))
        else:
            raise InputError(f"{path}: relationships[{k}]", "expected [subject_id, object_id, predicate]")
        if s is None or o is None or not p:
            raise InputError(f"{path}: relationships[{k}]", "missing subject, object or predicate")
        if not isinstance(p, str):
            raise InputError(f"{path}: relationships[{k}]", f"the predicate must be text, got {str(p)[:40]!r}")
        where = f"{path}: relationships[{k}]"
        out.append((_key(s, where), _key(o, where), p))
    return out


#: Why an annotation is not an object of its scene (the keys of ``read_coco``'s ``dropped``).
DROP_REASONS = ("placeholder category", "empty box", "crowd or ignore region")


def drop_summary(dropped: Mapping[str, int]) -> str | None:
    """One line saying how many annotations were not taken as objects, and why; None when none were."""
    total = sum(dropped.values())
    if not total:
        return None
    parts = ", ".join(f"{dropped[r]} {r}" for r in DROP_REASONS if dropped.get(r))
    return f"{total} annotation(s) not taken as objects: {parts}"


def read_coco(instances: str | Path, relationships_dir: str | Path | None = None,
              category_map: CategoryMap | None = None, ignore_categories: Iterable[str] = (),
              onto: Ontology | None = None, dropped: dict[str, int] | None = None) -> list[Scene]:
    """Core scenes (one per image, in file order) from COCO instances and per-image relationships.

    An annotation with ``iscrowd: 1`` (or ``ignore: 1``) is no object: as in COCO's own
    evaluation (pycocotools), it is an ignore region of its class, kept in the scene's
    ``ignore_regions`` (``{"class", "bbox", "crowd"}``): a detection on it is neither a hit nor a
    false positive, and it is never a miss (:func:`perception.objects_eval.average_precision`).

    Args:
        instances: the COCO instances JSON.
        relationships_dir: folder of per-image JSONs (``<image stem>.json``) with ``relationships``.
        category_map: extra category name -> (class, colour) entries.
        ignore_categories: category names whose annotations are dropped (placeholders).
        dropped: when given, counts (by :data:`DROP_REASONS`) of the annotations not taken as objects.

    Raises:
        InputError: unreadable files, values of the wrong type, unknown categories or predicates,
            dangling relationships.
    """
    onto = onto or Ontology.load()
    path = Path(instances)
    raw = read_json(path, "COCO instances file")
    if not isinstance(raw, dict) or "images" not in raw or "annotations" not in raw:
        raise InputError(str(path), "not a COCO instances file (needs 'images' and 'annotations')")
    counts = dropped if dropped is not None else {}
    for reason in DROP_REASONS:
        counts.setdefault(reason, 0)
    ignore = {str(c) for c in ignore_categories}
    cats: dict[int | str, tuple[str, str | None] | None] = {}
    for k, c in enumerate(_records(raw, "categories", path)):
        name = str(c.get("name", ""))
        cid = _key(c.get("id"), f"{path}: categories[{k}].id")
        cats[cid] = None if name in ignore else map_category(name, f"{path}: category {name!r}", category_map)
    by_image: dict[int | str, list[Mapping[str, Any]]] = {}
    for k, ann in enumerate(_records(raw, "annotations", path)):
        _key(ann.get("id"), f"{path}: annotations[{k}].id")
        by_image.setdefault(_key(ann.get("image_id"), f"{path}: annotations[{k}].image_id"), []).append(ann)
    scenes = []
    for k, img in enumerate(_records(raw, "images", path)):
        image_id = _key(img.get("id"), f"{path}: images[{k}].id")
        file_name = str(img.get("file_name", image_id))
        objects, regions = [], []
        for ann in sorted(by_image.get(image_id, []), key=lambda a: (str(type(a.get("id"))), a.get("id"))):
            where = f"{path}: annotation {ann.get('id')}"
            category = ann.get("category_id")
            if not isinstance(category, int | str) or isinstance(category, bool) or category not in cats:
                raise InputError(where, f"unknown category id {str(category)[:40]!r}")
            mapped = cats[category]
            box = _box(ann, where)
            crowd, ignored = _flag(ann, "iscrowd", where), _flag(ann, "ignore", where)
            if mapped is None:
                counts["placeholder category"] += 1
                continue
            if box is None:
                counts["empty box"] += 1
                continue
            cls, colour = mapped
            if crowd or ignored:
                counts["crowd or ignore region"] += 1
                regions.append({"class": cls, "bbox": box, "crowd": crowd})
                continue
            attrs = _attr_tokens(ann.get("attributes"), onto)
            if colour and not any(onto.kind_of(a) == "colour" for a in attrs):
                attrs.insert(0, colour)
            if cls not in onto.ripeness_classes:
                attrs = [a for a in attrs if onto.kind_of(a) != "ripeness"]
            obj: dict[str, object] = {"id": ann["id"], "class": cls, "bbox": box, "attributes": attrs}
            if "score" in ann:
                obj["score"] = ann["score"]
            objects.append(obj)
        ids = {o["id"] for o in objects}
        relations = []
        rel_path = Path(relationships_dir) / f"{Path(file_name).stem}.json" if relationships_dir else None
        for s, o, text in _relationships(rel_path) if rel_path else []:
            pred, swap = normalise_predicate(text, f"{rel_path}: predicate {text!r}")
            if swap:
                s, o = o, s
            if s not in ids or o not in ids:
                raise InputError(str(rel_path), f"relationship [{s}, {o}, {text!r}] names an annotation "
                                                "that is not an object of this image")
            relations.append({"subject": s, "predicate": pred, "object": o})
        scene = {"scene_id": Path(file_name).stem, "image": file_name, "width": img.get("width"),
                 "height": img.get("height"), "coco_image_id": image_id}
        scene = {k: v for k, v in scene.items() if v is not None}
        if regions:
            scene["ignore_regions"] = regions
        scene.update(objects=objects, relations=relations)
        scenes.append(scene_from_json(scene, f"{path}: image {file_name}", onto))
    return scenes


def _category_of(obj: _CocoObject, categories: Mapping[tuple[str, str | None], int]) -> int:
    colour = next((a for a in obj.get("attributes", []) if (obj["class"], a) in categories), None)
    return categories.get((obj["class"], colour), categories.get((obj["class"], None), 0))


def write_coco(scenes: Iterable[Scene], instances: str | Path, relationships_dir: str | Path | None = None,
               categories: Mapping[tuple[str, str | None], str] | None = None,
               onto: Ontology | None = None) -> Path:
    """Write COCO instances (+ one relationships JSON per image) in the annotation tool's layout.

    Args:
        categories: (class, colour) -> category name; default one category per ontology class.
            A fruit's colour is written as ``{"color": ...}`` when it is not the category's.

    Annotation ids are the scene's object ids when they are unique across all scenes,
    otherwise renumbered 1, 2, ...; relationships use the ids written.
    """
    onto = onto or Ontology.load()
    cat_names: dict[tuple[str, str | None], str] = dict(categories) if categories else {
        (c, None): c for c in onto.classes}
    cat_ids = {key: k + 1 for k, key in enumerate(cat_names)}
    scenes = list(scenes)
    all_ids = [o.id for s in scenes for o in s.objects]
    renumber = len(set(all_ids)) != len(all_ids) or any(i < 0 for i in all_ids)
    images, annotations, next_id = [], [], 1
    rel_dir = Path(relationships_dir) if relationships_dir else None
    if rel_dir:
        rel_dir.mkdir(parents=True, exist_ok=True)
    for n, scene in enumerate(scenes, start=1):
        raw = scene.to_json()
        file_name = str(raw.get("image") or f"{scene.scene_id}.jpg")
        width = raw.get("width") or int(max([o.bbox_px[2] for o in scene.objects] + [1]))
        height = raw.get("height") or int(max([o.bbox_px[3] for o in scene.objects] + [1]))
        images.append({"id": n, "file_name": file_name, "width": width, "height": height})
        new_id = {}
        for obj in raw["objects"]:
            new_id[obj["id"]] = next_id if renumber else obj["id"]
            next_id += 1
            x1, y1, x2, y2 = obj["bbox"]
            cat = _category_of(obj, cat_ids)
            ann: dict[str, object] = {"id": new_id[obj["id"]], "image_id": n, "category_id": cat,
                                   "bbox": [x1, y1, x2 - x1, y2 - y1], "area": (x2 - x1) * (y2 - y1),
                                   "iscrowd": 0, "segmentation": []}
            colour = [a for a in obj["attributes"] if onto.kind_of(a) == "colour"]
            if colour and list(cat_names)[cat - 1][1] != colour[0]:
                ann["attributes"] = {"color": colour[0]}
            if obj.get("score", 1.0) != 1.0:
                ann["score"] = obj["score"]
            annotations.append(ann)
        if rel_dir:
            rels = [[new_id[r.subject], new_id[r.object], r.predicate.replace("_", " ")] for r in scene.relations]
            per_image = {"image": images[-1], "categories": [{"id": str(i), "name": cat_names[k]}
                                                             for k, i in cat_ids.items()],
                         "annotations": [], "relationships": rels}
            (rel_dir / f"{Path(file_name).stem}.json").write_text(json.dumps(per_image, indent=1) + "\n",
                                                                   encoding="utf-8")
    out = Path(instances)
    out.parent.mkdir(parents=True, exist_ok=True)
    coco = {"images": images, "annotations": annotations,
            "categories": [{"id": i, "name": cat_names[k], "supercategory": "greenhouse"} for k, i in cat_ids.items()]}
    out.write_text(json.dumps(coco, indent=1) + "\n", encoding="utf-8")
    return out
