"""Import / export dispatch for the CLI: one entry per outside format."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from agrilogic.errors import InputError
from agrilogic.gates import AdmissionConfig
from agrilogic.scene import Scene
from perception.data.coco import read_coco, write_coco
from perception.data.laboro import read_laboro, write_laboro
from perception.data.sggbench import read_custom_prediction, write_custom_prediction
from perception.data.vgh5 import read_vg, write_vg


def _size(text: str | None) -> tuple[int, int] | None:
    if not text:
        return None
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise InputError("--image-size", f"expected WxH, e.g. 1280x720, got {text!r}") from None
    return w, h


def import_scenes(args: argparse.Namespace, dropped: dict[str, int] | None = None) -> list[Scene]:
    """Core scenes from ``args.source`` (coco, vg, sggbench, laboro) at ``args.input``.

    ``dropped`` (coco, laboro): filled with the counts of annotations not taken as objects, by reason
    (:data:`perception.data.coco.DROP_REASONS`).
    """
    if args.source == "coco":
        return read_coco(args.input, args.relationships, dropped=dropped)
    if args.source == "vg":
        return read_vg(args.input, args.split)
    if args.source == "laboro":
        return read_laboro(args.input, args.split or "train", dropped=dropped)
    pred = Path(args.input)
    info = Path(args.info) if args.info else pred.parent / "custom_data_info.json"
    return read_custom_prediction(pred, info, args.images, args.box_frame, _size(args.image_size),
                                  gates=AdmissionConfig(args.tau_det, args.k_rel))


def export_scenes(target: str, scenes: Sequence[Scene], out: str, relationships: str | None = None) -> Path:
    """Write ``scenes`` as ``target`` (coco, vg, sggbench, laboro); returns what was written."""
    if target == "coco":
        return write_coco(scenes, out, relationships)
    if target == "vg":
        splits = {s.scene_id: str(s.extras.get("split", "train")) for s in scenes}
        return write_vg(scenes, out, splits)
    if target == "laboro":
        return write_laboro(scenes, out)

    return write_custom_prediction(scenes, out)
