"""The whole scene-graph generator: detector (Eqs. 8-10) + Motifs (Eqs. 11-14) + colour head.

Training (:meth:`SceneGraphModel.losses`) runs the detector's own losses (Eq. 10) and, on the
ground-truth boxes, the decoder's label cross-entropy, the colour cross-entropy and the
predicate cross-entropy over R ∪ {∅} on sampled pairs (every related pair, up to
``max_fg_pairs``, plus unrelated pairs up to ``max_pairs`` in all, as SGG-Benchmark samples).
Inference (:meth:`SceneGraphModel.predict`) follows the three protocols of Section 4.2:
``predcls`` (GT boxes and labels), ``sgcls`` (GT boxes, labels decoded by Eq. 11) and
``sgdet`` (the full cascade). In SGDet the object labels and scores s_i are the detector's
(Eq. 9, ``sgdet_labels="detector"``) or the Motifs decoder's (``"context"``).
In SGDet the ``max_objects`` best-scored detections are the objects, and every ordered pair of
them reaches the relation head unless ``rel_candidates`` (None, the default, as SGG-Benchmark)
caps the pairs, ranked by s_i * s_j * max_r softmax(beta)_r. That prior knows the two classes,
not where the boxes are: a cap keeps an arbitrary subset of the pairs of a common class pair
(it cut 117 of 119 attached fruit-pedicel pairs from six test scenes, docs/perception.md), so
no profile sets it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from agrilogic.errors import InputError
from agrilogic.jsonio import JsonObject
from perception.boxes import union_box
from perception.model.attributes import ColourHead, colour_loss
from perception.model.detector import DetectorConfig, build_detector, feature_dim, pool_channels, roi_features, roi_pool
from perception.model.motifs import MotifsConfig, ObjectContext, RelationHead

if TYPE_CHECKING:
    from torchvision.models.detection.image_list import ImageList

MODES = ("predcls", "sgcls", "sgdet")


@dataclass(frozen=True)
class ModelConfig:
    """Everything that shapes the network (written beside each checkpoint)."""

    detector: DetectorConfig = field(default_factory=DetectorConfig)
    motifs: MotifsConfig = field(default_factory=MotifsConfig)
    num_predicates: int = 4
    num_colours: int = 3
    relations: bool = True
    sgdet_labels: str = "detector"
    max_pairs: int = 256
    max_fg_pairs: int = 64
    max_objects: int = 40
    rel_candidates: int | None = None

    def to_json(self) -> JsonObject:
        return {"detector": self.detector.to_json(), "motifs": self.motifs.to_json(),
                **{k: getattr(self, k) for k in ("num_predicates", "num_colours", "relations", "sgdet_labels",
                                                 "max_pairs", "max_fg_pairs", "max_objects", "rel_candidates")}}

    @staticmethod
    def from_json(raw: dict[str, Any]) -> ModelConfig:
        rest = {k: v for k, v in raw.items() if k not in ("detector", "motifs")}
        return ModelConfig(DetectorConfig(**raw.get("detector", {})), MotifsConfig(**raw.get("motifs", {})), **rest)


class SceneGraphModel(nn.Module):
    """Faster R-CNN-FPN + Motifs + colour head; labels inside are 1-based (0 = background)."""

    relation_loss_weights: torch.Tensor
    pair_label_counts: torch.Tensor

    def __init__(self, config: ModelConfig, freq_bias: np.ndarray | None = None) -> None:
        super().__init__()
        self.config = config
        self.detector = build_detector(config.detector)
        c = config.detector.num_classes + 1
        d = feature_dim(self.detector)
        self.context = ObjectContext(d, c, config.motifs)
        ctx = 2 * config.motifs.hidden
        self.relation = RelationHead(ctx, pool_channels(self.detector), 7, config.detector.num_classes,
                                     config.num_predicates, freq_bias, config.motifs)
        self.colour = ColourHead(d + ctx, config.num_colours)
        # class weights of the predicate cross-entropy over [background, R...] (1 = unweighted);
        # set by the trainer from its config (relation_weights) at every start: not saved
        self.register_buffer("relation_loss_weights", torch.ones(config.num_predicates + 1), persistent=False)
        # training-split predicate counts for labelling multi-predicate pairs (zeros: at random); not saved
        self.register_buffer("pair_label_counts", torch.zeros(config.num_predicates), persistent=False)

    # -- shared pieces ---------------------------------------------------------------------
    def _backbone(self, images: list[torch.Tensor], targets: list[dict[str, torch.Tensor]] | None = None
                  ) -> tuple[ImageList, list[dict[str, torch.Tensor]] | None, dict[str, torch.Tensor]]:
        images_t, targets_t = self.detector.transform(images, targets)
        return images_t, targets_t, self.detector.backbone(images_t.tensors)

    def _pairs_logits(self, d: torch.Tensor, boxes: torch.Tensor, labels: torch.Tensor, pairs: torch.Tensor,
                      features: dict[str, torch.Tensor], size: tuple[int, int]) -> torch.Tensor:
        ub = torch.as_tensor(union_box(boxes[pairs[:, 0]].detach().cpu().numpy(),
                                       boxes[pairs[:, 1]].detach().cpu().numpy()), dtype=boxes.dtype)
        pooled = roi_pool(self.detector, {k: v[:1] for k, v in features.items()}, [ub.to(boxes.device)], [size])
        out: torch.Tensor = self.relation(d, pooled, self.relation.masks(boxes, pairs, size), pairs, labels)
        return out

    # -- training --------------------------------------------------------------------------
    def losses(self, images: list[torch.Tensor], targets: list[dict[str, torch.Tensor]],
               generator: torch.Generator | None = None, train_detector: bool = True) -> dict[str, torch.Tensor]:
        """Training losses. ``targets``: boxes (N, 4) px, labels (N,) 1-based, colours (N,), relations (M, 3)."""
        tv = [{"boxes": t["boxes"], "labels": t["labels"]} for t in targets]
        images_t, targets_t, features = self._backbone(images, tv)
        assert targets_t is not None
        return self.losses_from(images_t, targets_t, features, targets, generator, train_detector)

    def losses_cached(self, cached: dict[str, torch.Tensor], images_t: ImageList,
                      targets_t: list[dict[str, torch.Tensor]], targets: list[dict[str, torch.Tensor]],
                      generator: torch.Generator | None = None, train_detector: bool = True) -> dict[str, torch.Tensor]:
        """:meth:`losses` from the frozen trunk's cached output (``perception.model.cache``)."""
        features = self.detector.backbone.from_cached(cached)
        return self.losses_from(images_t, targets_t, features, targets, generator, train_detector)

    def losses_from(self, images_t: ImageList, targets_t: list[dict[str, torch.Tensor]],
                    features: dict[str, torch.Tensor], targets: list[dict[str, torch.Tensor]],
                    generator: torch.Generator | None = None, train_detector: bool = True) -> dict[str, torch.Tensor]:
        """The losses of Eq. (10) and the heads, once the images went through the backbone."""
        out: dict[str, torch.Tensor] = {}
        if train_detector:
            proposals, rpn = self.detector.rpn(images_t, features, targets_t)
            _, roi = self.detector.roi_heads(features, proposals, images_t.image_sizes, targets_t)
            out.update(rpn)
            out.update(roi)
        boxes = [t["boxes"] for t in targets_t]
        feats, cls_logits = roi_features(self.detector, features, boxes, images_t.image_sizes)
        zero = feats.sum() * 0.0
        dec, col, rel = [zero], [zero], [zero]
        start = 0
        for k, t in enumerate(targets):
            n = len(t["labels"])
            if n == 0:
                continue
            sl = slice(start, start + n)
            start += n
            size = images_t.image_sizes[k]
            c, d, dec_logits, used = self.context(feats[sl], cls_logits[sl], boxes[k], size, t["labels"])
            dec.append(F.cross_entropy(dec_logits, t["labels"]))
            col.append(colour_loss(self.colour(feats[sl], c), t["colours"]))
            if self.config.relations and n > 1:
                pairs, target = self._sample_pairs(t["relations"].cpu(), n, generator)
                pairs, target = pairs.to(feats.device), target.to(feats.device)
                per_image = {name: v[k:k + 1] for name, v in features.items()}
                logits = self._pairs_logits(d, boxes[k], used, pairs, per_image, size)
                rel.append(F.cross_entropy(logits, target, weight=self.relation_loss_weights))
        out["loss_object_context"] = torch.stack(dec).sum() / max(len(dec) - 1, 1)
        out["loss_colour"] = torch.stack(col).sum() / max(len(col) - 1, 1)
        out["loss_relation"] = torch.stack(rel).sum() / max(len(rel) - 1, 1)
        return out

    def _sample_pairs(self, relations: torch.Tensor, n: int, generator: torch.Generator | None
                      ) -> tuple[torch.Tensor, torch.Tensor]:
        """Related pairs (one predicate each) + unrelated ones.

        A pair with several predicates (on simulated canopies almost every ``occluded`` or
        ``attached_to`` pair is also ``near``) is labelled with one drawn at random, or, once
        :attr:`pair_label_counts` is set (training ``pair_label="rarest"``), with its rarest
        predicate in the training split: the one-predicate-per-pair gate then keeps what the
        planner reads instead of the ubiquitous ``near``.
        """
        label = torch.zeros((n, n), dtype=torch.long)
        if len(relations):
            perm = torch.randperm(len(relations), generator=generator)
            ordered = relations[perm]
            if float(self.pair_label_counts.sum()) > 0:  # most frequent first: the rarest is written last
                freq = self.pair_label_counts.cpu()[ordered[:, 2]]
                ordered = ordered[torch.argsort(freq, descending=True, stable=True)]
            for s, o, p in ordered.tolist():
                label[s, o] = p + 1
        fg = torch.nonzero(label > 0)
        fg = fg[torch.randperm(len(fg), generator=generator)[: self.config.max_fg_pairs]]
        off = ~torch.eye(n, dtype=torch.bool)
        bg = torch.nonzero((label == 0) & off)
        bg = bg[torch.randperm(len(bg), generator=generator)[: max(self.config.max_pairs - len(fg), 0)]]
        pairs = torch.cat([fg, bg], dim=0)
        return pairs, label[pairs[:, 0], pairs[:, 1]]

    # -- inference -------------------------------------------------------------------------
    @torch.no_grad()
    def predict(self, images: list[torch.Tensor], mode: str = "sgdet",
                gt: list[dict[str, torch.Tensor]] | None = None,
                pair_score_floor: float | None = None) -> list[dict[str, np.ndarray]]:
        """Per image: boxes (px, original frame), labels (0-based), scores, pairs, rel_scores (P, |R|), colours.

        ``pair_score_floor``: score only the ordered pairs whose two objects both score at least
        this much (None: every pair, as the evaluation protocol wants). Given the admission gate's
        tau_det it changes nothing the gate lets through, since a relation with an object below
        tau_det is dropped as dangling (:func:`agrilogic.gates.admit`), while the relation head,
        which costs per pair, sees about a third of the pairs of a 640x360 canopy
        (BENCHMARKS.md, "bag plan throughput"). Object context (Eqs. 11-12) still runs over every
        detection, so the scores it does compute are those of the full prediction.
        """
        if mode not in MODES:
            raise InputError("mode", f"unknown mode {mode!r} (expected one of: {', '.join(MODES)})")
        if mode != "sgdet" and gt is None:
            raise InputError("mode", f"{mode} needs the ground-truth boxes")
        self.eval()
        device = next(self.parameters()).device
        images = [im.to(device) for im in images]
        originals = [(int(im.shape[-2]), int(im.shape[-1])) for im in images]
        images_t, _, features = self._backbone(images)
        sizes = images_t.image_sizes
        if mode == "sgdet":
            proposals, _ = self.detector.rpn(images_t, features)
            dets, _ = self.detector.roi_heads(features, proposals, sizes)
            boxes = [d["boxes"][: self.config.max_objects] for d in dets]
        else:
            assert gt is not None
            boxes = [g["boxes"].to(device) * _scale(sizes[k], originals[k]).to(device) for k, g in enumerate(gt)]
        feats, cls_logits = roi_features(self.detector, features, boxes, sizes)
        out, start = [], 0
        for k, b in enumerate(boxes):
            n = len(b)
            sl = slice(start, start + n)
            start += n
            res = self._image(k, b, feats[sl], cls_logits[sl], sizes[k], features, mode,
                              gt[k]["labels"].to(device) if gt is not None else None,
                              dets[k] if mode == "sgdet" else None, pair_score_floor)
            res["boxes"] = (b / _scale(sizes[k], originals[k]).to(device)).cpu().numpy().astype(np.float64)
            out.append(res)
        return out

    def _image(self, k: int, boxes: torch.Tensor, feats: torch.Tensor, cls_logits: torch.Tensor,
               size: tuple[int, int], features: dict[str, torch.Tensor], mode: str,
               gt_labels: torch.Tensor | None, det: dict[str, torch.Tensor] | None,
               pair_score_floor: float | None = None) -> dict[str, np.ndarray]:
        n = len(boxes)
        n_r = self.config.num_predicates
        if n == 0:
            return {"labels": np.zeros(0, np.int64), "scores": np.zeros(0), "pairs": np.zeros((0, 2), np.int64),
                    "rel_scores": np.zeros((0, n_r)), "colours": np.zeros((0, self.config.num_colours))}
        decode = mode != "predcls"
        c, d, dec_logits, used = self.context(feats, cls_logits, boxes, size, gt_labels if mode == "predcls" else None,
                                              decode=decode)
        if mode == "predcls":
            assert gt_labels is not None
            labels, scores = gt_labels, torch.ones(n, device=boxes.device)
        elif mode == "sgdet" and self.config.sgdet_labels == "detector" and det is not None:
            labels, scores = det["labels"][:n], det["scores"][:n]
        else:
            probs = F.softmax(dec_logits, dim=1)
            labels, scores = used, probs[torch.arange(n, device=boxes.device), used]
        ar = torch.arange(n, device=boxes.device)
        ii, jj = torch.meshgrid(ar, ar, indexing="ij")
        keep = ii != jj
        if pair_score_floor is not None:  # a margin below the floor: the gate compares rounded scores
            active = scores >= pair_score_floor - _FLOOR_MARGIN
            keep = keep & active[ii] & active[jj]
        pairs = torch.stack([ii[keep], jj[keep]], dim=1)
        pairs = self._candidates(pairs, labels, scores)
        if self.config.relations and len(pairs):
            per_image = {name: v[k:k + 1] for name, v in features.items()}
            rel = F.softmax(self._pairs_logits(d, boxes, labels, pairs, per_image, size), dim=1)[:, 1:]
        else:
            rel = torch.zeros((len(pairs), n_r), device=boxes.device)
        colours = F.softmax(self.colour(feats, c), dim=1)
        return {"labels": (labels - 1).cpu().numpy().astype(np.int64),
                "scores": scores.cpu().numpy().astype(np.float64),
                "pairs": pairs.cpu().numpy().astype(np.int64), "rel_scores": rel.cpu().numpy().astype(np.float64),
                "colours": colours.cpu().numpy().astype(np.float64)}

    def _candidates(self, pairs: torch.Tensor, labels: torch.Tensor, scores: torch.Tensor) -> torch.Tensor:
        """At most ``rel_candidates`` pairs, best first by s_i * s_j * max_r softmax(beta)_r (None: all)."""
        limit = self.config.rel_candidates
        if limit is None or len(pairs) <= limit:
            return pairs
        fg = labels - 1
        beta = self.relation.freq(fg[pairs[:, 0]] * self.relation.fg_classes + fg[pairs[:, 1]])
        prior = scores[pairs[:, 0]] * scores[pairs[:, 1]] * F.softmax(beta, dim=1)[:, 1:].max(dim=1).values
        keep = torch.argsort(prior, descending=True, stable=True)[:limit]
        return pairs[torch.sort(keep).values]


#: How far below ``pair_score_floor`` an object still takes part in pairs: the gate reads its score
#: rounded to 6 decimals (perception.graph.scene_json), so pairs are scored for a superset of it.
_FLOOR_MARGIN = 1e-5


def relation_weights(counts: np.ndarray, balance: float) -> torch.Tensor:
    """Cross-entropy weights [background, R...] from the training split's predicate counts.

    ``balance`` = alpha: predicate r gets ``(max_r' n_r' / n_r) ** alpha`` (0: all 1; 1: inverse
    frequency, the "reweight" baseline of SGG benchmarks), background keeps 1. On the simulated
    canopies ``near`` is 65-78 % of the relations; unweighted, the head learns to call every pair
    ``near`` and the planner never sees ``occluded`` or ``attached_to``.
    """
    n = np.maximum(np.asarray(counts, dtype=np.float64), 1.0)
    w = (n.max() / n) ** float(balance)
    return torch.as_tensor(np.concatenate([[1.0], w]), dtype=torch.float32)


def _scale(resized: tuple[int, int], original: tuple[int, int]) -> torch.Tensor:
    """[sx, sy, sx, sy] from the original to the network's frame (sizes are (h, w))."""
    sy, sx = resized[0] / original[0], resized[1] / original[1]
    return torch.tensor([sx, sy, sx, sy], dtype=torch.float32)
