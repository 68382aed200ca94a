"""SGG-Benchmark / Scene-Graph-Benchmark.pytorch prediction files -> core scenes, through the gates.

``custom_prediction.json`` (written with ``TEST.CUSTUM_EVAL True``) maps an image index
("0", "1", ...) to ``bbox`` (xyxy, sorted by score), ``bbox_labels`` and ``bbox_scores``,
``rel_pairs`` (indices into that box list), ``rel_labels`` and ``rel_scores`` (the best
foreground predicate of each pair, sorted by score) and sometimes ``rel_all_scores``.
``custom_data_info.json`` gives ``ind_to_classes`` and ``ind_to_predicates`` (index 0 is
``__background__``) and ``idx_to_files``.

The boxes are in the network's resized frame (shorter side 600, longer at most 1000, the
``get_size`` of maskrcnn-benchmark) unless ``box_frame="original"``; they are scaled back to
the image's pixels, which needs the image size (read from the image file, or given). The
scene then passes :func:`agrilogic.gates.admit` (tau_det, one predicate per pair, top K_rel).
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from pathlib import Path

from agrilogic.errors import InputError
from agrilogic.gates import AdmissionConfig, admit
from agrilogic.ontology import Ontology
from agrilogic.scene import Scene, read_json, scene_from_json
from perception.data.vocab_map import map_category, normalise_predicate
from perception.image_io import checked_header

BACKGROUND = "__background__"


def resized_size(width: int, height: int, min_size: int = 600, max_size: int = 1000) -> tuple[int, int]:
    """maskrcnn-benchmark's Resize.get_size: the (width, height) the network saw."""
    size = float(min_size)
    lo, hi = float(min(width, height)), float(max(width, height))
    if hi / lo * size > max_size:
        size = float(int(round(max_size * lo / hi)))
    if (width <= height and width == size) or (height <= width and height == size):
        return width, height
    if width < height:
        return int(size), int(size * height / width)
    return int(size * width / height), int(size)


def _image_size(path: Path | None, given: tuple[int, int] | None, where: str) -> tuple[int, int]:
    if given:
        return given
    if path is not None and path.exists():
        header = checked_header(path)  # the size from the header alone: no pixel is decoded
        return header.width_px, header.height_px
    raise InputError(where, "the image size is needed to undo the network resize: give the images "
                            "folder, --image-size WxH, or --box-frame original")


def read_custom_prediction(prediction: str | Path, info: str | Path, images_dir: str | Path | None = None,
                           box_frame: str = "resized", image_size: tuple[int, int] | None = None,
                           min_size: int = 600, max_size: int = 1000, gates: AdmissionConfig | None = None,
                           category_map: Mapping[str, tuple[str, str | None]] | None = None,
                           onto: Ontology | None = None) -> list[Scene]:
    """Admitted core scenes, one per image index, in index order.

    Raises:
        InputError: unreadable files, unknown class/predicate names, bad indices.
    """
    onto = onto or Ontology.load()
    pred_path, info_path = Path(prediction), Path(info)
    preds = read_json(pred_path, "custom_prediction.json")
    meta = read_json(info_path, "custom_data_info.json")
    if not isinstance(preds, dict) or not isinstance(meta, dict):
        raise InputError(str(pred_path), "expected a JSON object keyed by image index")
    classes = [None if c == BACKGROUND else map_category(c, f"{info_path}: class {c!r}", category_map)
               for c in meta.get("ind_to_classes", [])]
    predicates = [None if p == BACKGROUND else normalise_predicate(p, f"{info_path}: predicate {p!r}")
                  for p in meta.get("ind_to_predicates", [])]
    files = meta.get("idx_to_files", [])
    if box_frame not in ("resized", "original"):
        raise InputError("box_frame", f"expected 'resized' or 'original', got {box_frame!r}")
    scenes = []
    for key in sorted(preds, key=lambda k: int(k)):
        entry, where = preds[key], f"{pred_path}: image {key}"
        idx = int(key)
        file = Path(files[idx]) if idx < len(files) else None
        if file is not None and images_dir is not None:
            file = Path(images_dir) / file.name
        sx = sy = 1.0
        if box_frame == "resized":
            w, h = _image_size(file, image_size, where)
            rw, rh = resized_size(w, h, min_size, max_size)
            sx, sy = w / rw, h / rh
        objects = []
        try:
            for k, (box, lab, score) in enumerate(zip(entry["bbox"], entry["bbox_labels"], entry["bbox_scores"],
                                                      strict=True)):
                mapped = classes[int(lab)] if 0 <= int(lab) < len(classes) else None
                if mapped is None:
                    raise InputError(where, f"bbox_labels[{k}] = {lab} is background or out of range")
                x1, y1, x2, y2 = (float(v) for v in box)
                objects.append({"id": k, "class": mapped[0], "bbox": [x1 * sx, y1 * sy, x2 * sx, y2 * sy],
                                "score": float(score), "attributes": [mapped[1]] if mapped[1] else []})
            relations = []
            for (s, o), lab, score in zip(entry["rel_pairs"], entry["rel_labels"], entry["rel_scores"], strict=True):
                mapped_p = predicates[int(lab)] if 0 <= int(lab) < len(predicates) else None
                if mapped_p is None:
                    raise InputError(where, f"rel_labels value {lab} is background or out of range")
                s, o = (int(o), int(s)) if mapped_p[1] else (int(s), int(o))
                relations.append({"subject": s, "predicate": mapped_p[0], "object": o, "score": float(score)})
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(where, f"malformed prediction entry ({exc})") from None
        raw: dict[str, object] = {"scene_id": file.stem if file else f"image-{idx}", "objects": objects,
                               "relations": relations}
        if file is not None:
            raw["image"] = str(file)
        scene = scene_from_json(raw, where, onto)
        scenes.append(admit(scene, gates or AdmissionConfig(), onto.relations).scene)
    return scenes


def write_custom_prediction(scenes: Iterable[Scene], out_dir: str | Path, box_frame: str = "resized",
                            min_size: int = 600, max_size: int = 1000, onto: Ontology | None = None) -> Path:
    """Write scenes as ``custom_prediction.json`` + ``custom_data_info.json`` (for their tools)."""
    onto = onto or Ontology.load()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    classes, predicates = [BACKGROUND, *onto.classes], [BACKGROUND, *onto.relations]
    result: dict[str, object] = {}
    files = []
    for n, scene in enumerate(scenes):
        objs = sorted(scene.objects, key=lambda o: -o.score)
        index = {o.id: k for k, o in enumerate(objs)}
        sx = sy = 1.0
        if box_frame == "resized":
            given = (int(scene.extras["width"]), int(scene.extras["height"])) \
                if scene.extras.get("width") and scene.extras.get("height") else None
            image = scene.extras.get("image")
            w, h = _image_size(Path(str(image)) if image else None, given, scene.source)
            rw, rh = resized_size(w, h, min_size, max_size)
            sx, sy = rw / w, rh / h
        rels = sorted(scene.relations, key=lambda r: -r.score)
        result[str(n)] = {
            "bbox": [[o.bbox_px[0] * sx, o.bbox_px[1] * sy, o.bbox_px[2] * sx, o.bbox_px[3] * sy] for o in objs],
            "bbox_labels": [classes.index(o.cls) for o in objs],
            "bbox_scores": [o.score for o in objs],
            "rel_pairs": [[index[r.subject], index[r.object]] for r in rels],
            "rel_labels": [predicates.index(r.predicate) for r in rels],
            "rel_scores": [r.score for r in rels],
        }
        files.append(str(scene.extras.get("image", f"{scene.scene_id}.jpg")))
    (out / "custom_prediction.json").write_text(json.dumps(result) + "\n", encoding="utf-8")
    info = {"idx_to_files": files, "ind_to_classes": classes, "ind_to_predicates": predicates}
    (out / "custom_data_info.json").write_text(json.dumps(info, indent=1) + "\n", encoding="utf-8")
    return out
