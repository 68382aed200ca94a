"""Inference: a checkpoint folder (or user weights) + an image -> a core scene, through the gates.

:func:`load_model` reads ``config.json`` + ``checkpoint.pt`` of a training run (or a bare
``.pt``). ``weights`` may be a file of user-trained weights: a full state dict of this model,
or just a torchvision Faster R-CNN's (loaded into the detector). :class:`Predictor` turns one
image into the scene the planner reads: every detection with s_i >= tau_det and, per ordered
pair, its best predicate; then :func:`agrilogic.gates.admit` keeps one predicate per pair and
the top K_rel triplets by s_i * s_j * s_rel (Eqs. 15, 20). Colour is given to fruit only;
rigidity is never written (Eq. 17 is applied downstream).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch

from agrilogic.errors import InputError
from agrilogic.gates import AdmissionConfig, admit
from agrilogic.jsonio import JsonObject
from agrilogic.ontology import Ontology
from agrilogic.scene import scene_from_json
from perception.graph import Prediction, default_vocab, scene_json
from perception.model.folder import open_model_folder
from perception.model.sgg import SceneGraphModel
from perception.model.tensors import load_image, target
from perception.model.weights import first_line, load_state_into, load_weights, pick_device

CHECKPOINT, CONFIG = "checkpoint.pt", "config.json"


def load_model(checkpoint: str | Path, weights: str | Path | None = None,
               device: str = "cpu") -> tuple[SceneGraphModel, JsonObject]:
    """The model of a model folder (``config.json`` + ``checkpoint.pt``), optionally re-weighted.

    The folder is opened by :func:`~perception.model.folder.open_model_folder` (digests checked,
    configuration validated, weights read as data only), whichever way it was named.

    Raises:
        InputError: the folder is unusable (one line: missing, damaged, foreign or unverified files,
            weights that do not fit its configuration), or it has no checkpoint and no ``weights``.
    """
    opened = open_model_folder(checkpoint)
    config = opened.config
    if opened.state is not None:  # the checkpoint holds every weight: no need to read the ImageNet ones first
        config = replace(config, detector=replace(config.detector, pretrained=False))
    elif weights is None:
        raise InputError(str(opened.folder), f"no {CHECKPOINT} here and no --weights given")
    try:
        model = SceneGraphModel(config)
    except (RuntimeError, ValueError, TypeError) as exc:
        raise InputError(str(opened.folder / CONFIG), f"cannot build the configured network ({first_line(exc)})") \
            from None
    if opened.state is not None:
        load_state_into(model, opened.state, str(opened.folder / CHECKPOINT))
    if weights is not None:
        load_weights(model, weights)
    model.to(pick_device(device))
    model.eval()
    return model, opened.meta


def as_prediction(raw: dict[str, np.ndarray], image_id: str) -> Prediction:
    return Prediction(image_id, raw["boxes"], raw["labels"], raw["scores"], raw["pairs"], raw["rel_scores"],
                      raw["colours"])


@dataclass
class Predictor:
    """A loaded model plus the gates; one image in, one admitted core scene out."""

    model: SceneGraphModel
    gates: AdmissionConfig = AdmissionConfig()
    name: str = "model"

    def raw(self, image: torch.Tensor, mode: str = "sgdet", gt: dict[str, torch.Tensor] | None = None,
            gated: bool = False) -> dict[str, np.ndarray]:
        """The model's prediction; ``gated``: relations only between objects the node gate will admit
        (s_i >= tau_det), all that :meth:`scene` keeps, at a third of the relation head's cost."""
        floor = self.gates.tau_det if gated else None
        return self.model.predict([image], mode, [gt] if gt is not None else None, pair_score_floor=floor)[0]

    def scene(self, image_path: str | Path, scene_id: str | None = None) -> dict[str, object]:
        """The admitted scene (SGDet) of one image, as core-format JSON."""
        path = Path(image_path)
        image = load_image(path)
        pred = as_prediction(self.raw(image, "sgdet", gated=True), scene_id or path.stem)
        raw = scene_json(pred, default_vocab(), image=str(path))
        raw["width"], raw["height"] = int(image.shape[-1]), int(image.shape[-2])
        onto = Ontology.load()
        checked = scene_from_json(raw, str(path), onto)
        report = admit(checked, self.gates, onto.relations)
        out = report.scene.to_json()
        out["perception"] = {"model": self.name, "mode": "sgdet", "backbone": self.model.config.detector.backbone,
                             "candidates": {"objects": len(checked.objects), "relations": len(checked.relations)},
                             "gates": {"tau_det": self.gates.tau_det, "k_rel": self.gates.k_rel}}
        return out

    def evaluate_sample(self, image: torch.Tensor, gt_target: dict[str, torch.Tensor], mode: str,
                        image_id: str) -> Prediction:
        """The prediction evaluated under ``mode`` (GT boxes/labels given for PredCls and SGCls)."""
        return as_prediction(self.raw(image, mode, gt_target if mode != "sgdet" else None), image_id)


__all__ = ["Predictor", "as_prediction", "load_model", "target"]
