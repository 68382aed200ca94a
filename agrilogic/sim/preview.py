"""preview.png: the RGB frame with ground-truth boxes, ids and key relations drawn.

Boxes are coloured by class; ``occluded`` edges are red arrows from the occluder to
the occluded object, ``attached_to`` edges thin yellow lines; the reference target
has a thick white box. A side panel lists the labels and the occlusion facts.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from agrilogic.sim.ground_truth import graph_records

if TYPE_CHECKING:
    from PIL.Image import Image as PILImage

CLASS_RGB = {"fruit": (255, 90, 60), "leaf": (60, 220, 90), "stem": (80, 160, 255),
             "pedicel": (200, 120, 255)}


def draw_preview(rgb: np.ndarray, graph: Mapping[str, object], labels: dict[str, object]) -> PILImage:
    """A PIL image: the annotated frame plus a 260-px text panel on the right."""
    from PIL import Image, ImageDraw

    h, w = rgb.shape[:2]
    panel = 260
    img = Image.new("RGB", (w + panel, h), (24, 24, 24))
    img.paste(Image.fromarray(rgb), (0, 0))
    draw = ImageDraw.Draw(img)
    objs = {int(o["id"]): o for o in graph_records(graph, "objects")}

    def centre(i: int) -> tuple[float, float]:
        b = objs[i]["bbox"]
        return ((b[0] + b[2]) / 2, (b[1] + b[3]) / 2)

    lines = 1 if w < 900 else 2
    for r in graph_records(graph, "relations"):
        s, p, o = int(r["subject"]), str(r["predicate"]), int(r["object"])
        if p == "attached_to":
            draw.line([centre(s), centre(o)], fill=(230, 210, 60), width=lines)
    for i, obj in objs.items():
        b = obj["bbox"]
        colour = CLASS_RGB.get(str(obj["class"]), (255, 255, 255))
        draw.rectangle(b, outline=colour, width=lines)
        tag = f"{i}" + (f" {obj['attributes'][0]}" if obj["attributes"] else "")
        draw.text((b[0] + 2, b[1] + 1), tag, fill=colour)
    occ = []
    for r in graph_records(graph, "relations"):
        s, p, o = int(r["subject"]), str(r["predicate"]), int(r["object"])
        if p == "occluded":
            (x0, y0), (x1, y1) = centre(o), centre(s)
            draw.line([(x0, y0), (x1, y1)], fill=(255, 40, 40), width=lines + 1)
            draw.ellipse([x1 - 3, y1 - 3, x1 + 3, y1 + 3], fill=(255, 40, 40))
            occ.append(f"{s} {objs[s]['class']} occluded by {o} {objs[o]['class']}")
    target = labels.get("target_id")
    if target is not None and int(target) in objs:  # type: ignore[call-overload]
        draw.rectangle(objs[int(target)]["bbox"], outline=(255, 255, 255),  # type: ignore[call-overload]
                       width=lines + 2)
    n_relations = len(graph_records(graph, "relations"))
    text = [f"scene {graph['scene_id']}",
            f"task: {labels['task']}",
            f"cooperation: {labels['cooperation']}",
            f"target: {labels['target_id']}",
            str(labels.get("rule", ""))[:38],
            f"objects: {len(objs)}  relations: {n_relations}",
            "", "occluded (red: occluder -> subject):"] + occ[:24]
    y = 6
    for line in text:
        draw.text((w + 8, y), line, fill=(235, 235, 235))
        y += 14
    return img
