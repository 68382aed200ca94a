"""The Visual-Genome-style h5 + dicts JSON that SGG-Benchmark / Scene-Graph-Benchmark train on.

Layout (as the seed paper's exporter writes it): ``VG-SGG.h5`` with ``boxes_1024`` (N, 4)
[cx, cy, w, h] scaled so the longer image side is 1024, ``labels`` (N, 1) and ``predicates``
(M, 1) 1-based (0 = background), ``attributes`` (N, A) 1-based with 0 padding,
``relationships`` (M, 2) global box indices, ``split`` (0 train/val, 2 test) and
``img_to_first_box`` / ``img_to_last_box`` / ``img_to_first_rel`` / ``img_to_last_rel``
(-1 when empty); ``VG-SGG-dicts.json`` with ``label_to_idx`` / ``idx_to_label``,
``predicate_to_idx`` / ... / ``attribute_to_idx``; ``image_data.json``, one entry per image
in h5 order (``image_id``, ``width``, ``height``, ``file_name``, ``split``). SGG-Benchmark
reads the images as ``<img_dir>/<image_id>.jpg``.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from agrilogic.errors import InputError
from agrilogic.ontology import Ontology
from agrilogic.scene import Scene, read_json, scene_from_json
from perception.data.vocab_map import map_category, normalise_predicate

BOX_SCALE = 1024
FILES = ("VG-SGG.h5", "VG-SGG-dicts.json", "image_data.json")


def _h5() -> Any:
    try:
        import h5py
    except ImportError:
        raise InputError("vg-h5", "h5py is needed (pip install h5py, or the 'perception' extra)") from None
    return h5py


def _size(scene: Scene) -> tuple[int, int]:
    w = scene.extras.get("width") or int(np.ceil(max([o.bbox_px[2] for o in scene.objects] + [1])))
    h = scene.extras.get("height") or int(np.ceil(max([o.bbox_px[3] for o in scene.objects] + [1])))
    return int(w), int(h)


def write_vg(scenes: Iterable[Scene], out_dir: str | Path, splits: Mapping[str, str] | None = None,
             onto: Ontology | None = None) -> Path:
    """Write the three files into ``out_dir``; ``splits`` maps scene_id -> train/val/test (default train)."""
    h5py = _h5()
    onto = onto or Ontology.load()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    label_to_idx = {c: k + 1 for k, c in enumerate(onto.classes)}
    pred_to_idx = {p: k + 1 for k, p in enumerate(onto.relations)}
    attrs = onto.input_attribute_tokens
    attr_to_idx = {a: k + 1 for k, a in enumerate(attrs)}
    boxes: list[list[float]] = []
    labels: list[list[int]] = []
    att: list[list[int]] = []
    rels: list[list[int]] = []
    preds: list[list[int]] = []
    split: list[int] = []
    first_box: list[int] = []
    last_box: list[int] = []
    first_rel: list[int] = []
    last_rel: list[int] = []
    image_data: list[dict[str, object]] = []
    for n, scene in enumerate(scenes):
        w, h = _size(scene)
        scale = BOX_SCALE / max(w, h)
        start = len(boxes)
        index = {}
        for o in scene.objects:
            index[o.id] = len(boxes)
            x1, y1, x2, y2 = o.bbox_px
            boxes.append([(x1 + x2) / 2 * scale, (y1 + y2) / 2 * scale, (x2 - x1) * scale, (y2 - y1) * scale])
            labels.append([label_to_idx[o.cls]])
            row = [attr_to_idx[a] for a in o.attributes if a in attr_to_idx][:len(attrs)]
            att.append(row + [0] * (len(attrs) - len(row)))
        first_box.append(start if scene.objects else -1)
        last_box.append(len(boxes) - 1 if scene.objects else -1)
        r0 = len(rels)
        for r in scene.relations:
            rels.append([index[r.subject], index[r.object]])
            preds.append([pred_to_idx[r.predicate]])
        first_rel.append(r0 if len(rels) > r0 else -1)
        last_rel.append(len(rels) - 1 if len(rels) > r0 else -1)
        sp = (splits or {}).get(scene.scene_id, "train")
        split.append(2 if sp == "test" else 0)
        image_data.append({"image_id": n, "width": w, "height": h, "scene_id": scene.scene_id,
                           "file_name": str(scene.extras.get("image", f"{n}.jpg")), "split": sp})
    with h5py.File(out / FILES[0], "w") as f:
        f.create_dataset("boxes_1024", data=np.asarray(boxes, dtype=np.float32).reshape(-1, 4))
        f.create_dataset("labels", data=np.asarray(labels, dtype=np.int64).reshape(-1, 1))
        f.create_dataset("attributes", data=np.asarray(att, dtype=np.int64).reshape(-1, len(attrs)))
        f.create_dataset("relationships", data=np.asarray(rels, dtype=np.int64).reshape(-1, 2))
        f.create_dataset("predicates", data=np.asarray(preds, dtype=np.int64).reshape(-1, 1))
        for key, val in (("split", split), ("img_to_first_box", first_box), ("img_to_last_box", last_box),
                         ("img_to_first_rel", first_rel), ("img_to_last_rel", last_rel)):
            f.create_dataset(key, data=np.asarray(val, dtype=np.int64))
    dicts = {"label_to_idx": label_to_idx, "idx_to_label": {str(v): k for k, v in label_to_idx.items()},
             "predicate_to_idx": pred_to_idx, "idx_to_predicate": {str(v): k for k, v in pred_to_idx.items()},
             "attribute_to_idx": attr_to_idx, "idx_to_attribute": {str(v): k for k, v in attr_to_idx.items()}}
    (out / FILES[1]).write_text(json.dumps(dicts, indent=1) + "\n", encoding="utf-8")
    (out / FILES[2]).write_text(json.dumps(image_data, indent=1) + "\n", encoding="utf-8")
    return out


def read_vg(directory: str | Path, split: str | None = None, onto: Ontology | None = None) -> list[Scene]:
    """Core scenes from the three files in ``directory``; ``split`` = train / val / test filters.

    Without a ``split`` column in image_data.json, h5 split 2 is ``test`` and 0 is ``train``.

    Raises:
        InputError: missing files, unknown labels or predicates.
    """
    h5py = _h5()
    onto = onto or Ontology.load()
    d = Path(directory)
    for name in FILES:
        if not (d / name).exists():
            raise InputError(str(d / name), "missing (a VG-style dataset needs " + ", ".join(FILES) + ")")
    dicts = read_json(d / FILES[1], "VG dicts file")
    image_data = read_json(d / FILES[2], "VG image data file")
    labels = {int(k): map_category(v, f"{d / FILES[1]}: label {v!r}") for k, v in dicts["idx_to_label"].items()}
    preds = {int(k): normalise_predicate(v, f"{d / FILES[1]}: predicate {v!r}")
             for k, v in dicts["idx_to_predicate"].items()}
    attrs = {int(k): str(v).lower() for k, v in dicts.get("idx_to_attribute", {}).items()}
    allowed = set(onto.input_attribute_tokens)
    with h5py.File(d / FILES[0], "r") as f:
        arr = {k: np.asarray(f[k]) for k in f}
    scenes = []
    for n, info in enumerate(image_data):
        sp = info.get("split") or ("test" if arr["split"][n] == 2 else "train")
        if split is not None and sp != split:
            continue
        w, h = int(info["width"]), int(info["height"])
        scale = max(w, h) / BOX_SCALE
        b0, b1 = int(arr["img_to_first_box"][n]), int(arr["img_to_last_box"][n])
        objects = []
        for g in range(b0, b1 + 1) if b0 >= 0 else []:
            cx, cy, bw, bh = (float(v) * scale for v in arr["boxes_1024"][g])
            cls, colour = labels[int(arr["labels"][g, 0])]
            tokens = [attrs[a] for a in arr["attributes"][g] if a > 0 and attrs.get(int(a)) in allowed]
            if colour and colour not in tokens:
                tokens.insert(0, colour)
            objects.append({"id": g - b0, "class": cls, "bbox": [cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2],
                            "attributes": tokens if cls in onto.ripeness_classes else
                            [t for t in tokens if onto.kind_of(t) == "colour"]})
        r0, r1 = int(arr["img_to_first_rel"][n]), int(arr["img_to_last_rel"][n])
        relations = []
        for g in range(r0, r1 + 1) if r0 >= 0 else []:
            s, o = (int(v) - b0 for v in arr["relationships"][g])
            pred, swap = preds[int(arr["predicates"][g, 0])]
            relations.append({"subject": o if swap else s, "predicate": pred, "object": s if swap else o})
        raw = {"scene_id": str(info.get("scene_id", info.get("image_id", n))), "image": info.get("file_name"),
               "width": w, "height": h, "split": sp, "objects": objects, "relations": relations}
        scenes.append(scene_from_json(raw, f"{d / FILES[0]}: image {n}", onto))
    return scenes
