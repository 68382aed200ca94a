"""One image (+ its aligned depth) -> the admitted core scene, with the chosen relation source.

``learned`` is exactly :meth:`perception.model.predict.Predictor.scene` (the same bytes out);
``geometric`` and ``fused`` replace the prediction's relation scores
(:func:`perception.relations.source.apply_source`) before the same admission gates (Eqs. 15,
20). Imports torch (through the predictor): the perception extra.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

from agrilogic.errors import InputError
from agrilogic.gates import admit
from agrilogic.ontology import Ontology
from agrilogic.scene import scene_from_json
from perception.graph import default_vocab, scene_json
from perception.image_io import read_rgb
from perception.model.predict import Predictor, as_prediction
from perception.model.tensors import image_tensor
from perception.relations.depth import DepthView
from perception.relations.source import DEFAULT_SOURCE, apply_source, check_source

if TYPE_CHECKING:
    from torch import nn


def predict_scene(predictor: Predictor, image_path: str | Path, scene_id: str | None = None,
                  relations: str = DEFAULT_SOURCE, view: DepthView | None = None,
                  pixels: nn.Module | None = None) -> dict[str, Any]:
    """The admitted scene of one image; ``view`` (depth + intrinsics) for ``geometric``/``fused``.
    ``pixels``: a pixel classifier (:func:`perception.pixels.net.load`) whose hidden fruits and
    leaves are added to the detections before the relations (:mod:`perception.pixels.objects`;
    needs ``view`` and a depth-based source); the scene's ``perception.pixel_objects`` counts them.

    Raises:
        InputError: an unknown source, a depth-based one without ``view``, ``pixels`` with
            ``learned``, or a depth image of another size than the RGB image.
    """
    check_source(relations, view)
    if pixels is not None and relations == "learned":
        raise InputError("--pixel-objects", "added objects get their relations from depth: give --relations "
                                            "geometric or fused (the default with a depth image)")
    if relations == "learned":
        return predictor.scene(image_path, scene_id=scene_id)
    assert view is not None
    path = Path(image_path)
    rgb = read_rgb(path)
    image = image_tensor(rgb)
    hw = (int(image.shape[-2]), int(image.shape[-1]))
    pred = as_prediction(predictor.raw(image, "sgdet", gated=True), scene_id or path.stem)
    added = None
    if pixels is not None:
        from perception.pixels.net import class_probs
        from perception.pixels.objects import add_pixel_objects

        if hw != view.shape:
            raise InputError("--depth", f"the depth image is {view.shape[1]}x{view.shape[0]}, the RGB image "
                                        f"{hw[1]}x{hw[0]}: they must be aligned")
        probs = class_probs(pixels, rgb, view.depth_m, view.fx)
        pred, added = add_pixel_objects(pred, probs, view.depth_m, view.fx, predictor.gates.tau_det)
    pred = apply_source(pred, relations, view, predictor.gates.tau_det, image_hw=hw)
    raw = scene_json(pred, default_vocab(), image=str(path))
    raw["width"], raw["height"] = int(image.shape[-1]), int(image.shape[-2])
    onto = Ontology.load()
    checked = scene_from_json(raw, str(path), onto)
    report = admit(checked, predictor.gates, onto.relations)
    out = report.scene.to_json()
    out["perception"] = {"model": predictor.name, "mode": "sgdet", "relations": relations,
                         "backbone": predictor.model.config.detector.backbone,
                         "candidates": {"objects": len(checked.objects), "relations": len(checked.relations)},
                         "gates": {"tau_det": predictor.gates.tau_det, "k_rel": predictor.gates.k_rel}}
    if added is not None:
        out["perception"]["pixel_objects"] = added.to_json()
    return out
