"""One image (+ its aligned depth) -> the admitted core scene, with the chosen relation source.

``learned`` is exactly :meth:`perception.model.predict.Predictor.scene` (the same bytes out);
``geometric`` and ``fused`` replace the prediction's relation scores
(:func:`perception.relations.source.apply_source`) before the same admission gates (Eqs. 15,
20). Imports torch (through the predictor): the perception extra.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from agrilogic.gates import admit
from agrilogic.ontology import Ontology
from agrilogic.scene import scene_from_json
from perception.graph import default_vocab, scene_json
from perception.model.predict import Predictor, as_prediction
from perception.model.tensors import load_image
from perception.relations.depth import DepthView
from perception.relations.source import DEFAULT_SOURCE, apply_source, check_source


def predict_scene(predictor: Predictor, image_path: str | Path, scene_id: str | None = None,
                  relations: str = DEFAULT_SOURCE, view: DepthView | None = None) -> dict[str, Any]:
    """The admitted scene of one image; ``view`` (depth + intrinsics) for ``geometric``/``fused``.

    Raises:
        InputError: an unknown source, a depth-based one without ``view``, or a depth image of
            another size than the RGB image.
    """
    check_source(relations, view)
    if relations == "learned":
        return predictor.scene(image_path, scene_id=scene_id)
    path = Path(image_path)
    image = load_image(path)
    pred = as_prediction(predictor.raw(image, "sgdet", gated=True), scene_id or path.stem)
    pred = apply_source(pred, relations, view, predictor.gates.tau_det,
                        image_hw=(int(image.shape[-2]), int(image.shape[-1])))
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
    return out
