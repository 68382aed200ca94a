"""The two-stage detector of Section 3.2.2 (Eqs. 8-10): torchvision Faster R-CNN with an FPN.

Three backbones, chosen by :class:`DetectorConfig`:

* ``efficientnet_lite0``: EfficientNet-Lite0 with ImageNet weights from PyPI
  (``perception.model.efficientnet``), FPN on the stride-8/16/32 stages, at 360 / 640, frozen
  BatchNorm and frozen early blocks: the ``cpu`` profile's default;
* ``resnet50``: ResNet-50-FPN at shorter side 600 / longer side at most 1000 (Table 1);
* ``mobilenet_v3``: MobileNetV3-Large-FPN at 320 / 640.

``resnet50`` and ``mobilenet_v3`` start from scratch (``weights=None``: nothing is
downloaded); trained or user weights come in through a checkpoint. Anchors add the
aspect ratios 1:4 and 4:1 for thin stems and pedicels; class-wise NMS is 0.5 and the score
threshold is tau_det = 0.05 (Table 1). Labels inside torchvision are 1-based (0 = background).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import torch
from torch import nn
from torchvision.models.detection import FasterRCNN
from torchvision.models.detection.anchor_utils import AnchorGenerator
from torchvision.models.detection.backbone_utils import mobilenet_backbone, resnet_fpn_backbone
from torchvision.models.detection.faster_rcnn import FastRCNNPredictor, TwoMLPHead

from agrilogic.errors import InputError
from agrilogic.jsonio import JsonObject
from perception.model.backbones import BACKBONES
from perception.model.efficientnet import IMAGE_MEAN, IMAGE_STD, EfficientNetFPN

NORMS = ("group", "batch")
ASPECT_RATIOS = (0.25, 0.5, 1.0, 2.0, 4.0)  # h / w


@dataclass(frozen=True)
class DetectorConfig:
    """Detector settings (sizes in pixels of the network input).

    Attributes:
        backbone: ``resnet50`` or ``mobilenet_v3``.
        min_size / max_size: the resize of the shorter / longer image side (None: backbone default).
        num_classes: foreground classes (the ontology's |Omega|).
        score_thresh: the detector's floor: detections below it are dropped. The FACTs' own
            threshold is the admission gate's tau_det (Table 1: 0.05, ``agrilogic.gates``); the
            ``cpu`` profile detects down to 0.01 so that AP@0.5 sees the low-score tail.
        nms_thresh: class-wise NMS IoU (Table 1: 0.5).
        detections_per_img: the most detections kept per image.
        norm: ``group`` (GroupNorm; trains from scratch at batch sizes 1-2) or ``batch``
            (BatchNorm, torchvision's choice when no pretrained weights are loaded).
        representation: width d of the box head's f_i (torchvision: 1024).
        box_batch / rpn_batch: sampled RoIs / anchors per image in training (512 / 256).
        pretrained: ``efficientnet_lite0`` only: start from the ImageNet weights.
        frozen_blocks: ``efficientnet_lite0`` only: MBConv blocks (of 16) that take no gradient.
        fpn_channels: ``efficientnet_lite0`` only: the FPN width.
    """

    backbone: str = "mobilenet_v3"
    min_size: int | None = None
    max_size: int | None = None
    num_classes: int = 4
    score_thresh: float = 0.05
    nms_thresh: float = 0.5
    detections_per_img: int = 64
    norm: str = "group"
    representation: int = 1024
    box_batch: int = 512
    rpn_batch: int = 256
    pretrained: bool = True
    frozen_blocks: int = 11
    fpn_channels: int = 128

    def __post_init__(self) -> None:
        if self.backbone not in BACKBONES:
            raise InputError("backbone", f"unknown backbone {self.backbone!r} "
                                         f"(expected one of: {', '.join(BACKBONES)})")
        if self.norm not in NORMS:
            raise InputError("norm", f"unknown norm {self.norm!r} (expected one of: {', '.join(NORMS)})")

    @property
    def sizes(self) -> tuple[int, int]:
        default = {"resnet50": (600, 1000), "efficientnet_lite0": (360, 640)}.get(self.backbone, (320, 640))
        return (self.min_size or default[0], self.max_size or default[1])

    def to_json(self) -> JsonObject:
        return asdict(self)


def _norm(kind: str, groups: int) -> Callable[[int], nn.Module]:
    if kind == "batch":
        return nn.BatchNorm2d
    return lambda channels: nn.GroupNorm(groups, channels)


def build_detector(config: DetectorConfig) -> FasterRCNN:
    """An untrained Faster R-CNN-FPN for ``config`` (num_classes + 1 outputs with background)."""
    lo, hi = config.sizes
    if config.backbone == "resnet50":
        body = resnet_fpn_backbone(backbone_name="resnet50", weights=None, norm_layer=_norm(config.norm, 32),
                                   trainable_layers=5)
        anchors = AnchorGenerator(((32,), (64,), (128,), (256,), (512,)), (ASPECT_RATIOS,) * 5)
        extra: dict[str, list[float] | int] = {}
    elif config.backbone == "efficientnet_lite0":
        body = EfficientNetFPN(config.fpn_channels, config.pretrained, config.frozen_blocks)
        # four levels (strides 8, 16, 32 and the pooled 64), two sizes each; 8:1 for the tall thin stems
        anchors = AnchorGenerator(((16, 24), (32, 48), (64, 96), (128, 256)), ((*ASPECT_RATIOS, 8.0),) * 4)
        extra = {"image_mean": list(IMAGE_MEAN), "image_std": list(IMAGE_STD),
                 "rpn_pre_nms_top_n_test": 500, "rpn_post_nms_top_n_test": 300}
    else:
        body = mobilenet_backbone(backbone_name="mobilenet_v3_large", weights=None, fpn=True,
                                  norm_layer=_norm(config.norm, 8), trainable_layers=6)
        anchors = AnchorGenerator(((32, 64, 128, 256, 512),) * 3, (ASPECT_RATIOS,) * 3)
        extra = {"rpn_pre_nms_top_n_test": 300, "rpn_post_nms_top_n_test": 300}
    rep = config.representation
    return FasterRCNN(
        body, None, min_size=lo, max_size=hi, rpn_anchor_generator=anchors,
        box_head=TwoMLPHead(body.out_channels * 7 * 7, rep),
        box_predictor=FastRCNNPredictor(rep, config.num_classes + 1),
        box_score_thresh=config.score_thresh, box_nms_thresh=config.nms_thresh,
        box_detections_per_img=config.detections_per_img, box_batch_size_per_image=config.box_batch,
        rpn_batch_size_per_image=config.rpn_batch, **extra)


def roi_features(det: FasterRCNN, features: dict[str, torch.Tensor], boxes: Sequence[torch.Tensor],
                 image_sizes: list[tuple[int, int]]) -> tuple[torch.Tensor, torch.Tensor]:
    """Eq. (8)-(9) on given boxes: RoIAlign features f_i (N, d) and class logits (N, |Omega| + 1)."""
    pooled = det.roi_heads.box_roi_pool(features, list(boxes), image_sizes)
    f = det.roi_heads.box_head(pooled)
    logits, _ = det.roi_heads.box_predictor(f)
    return f, logits


def roi_pool(det: FasterRCNN, features: dict[str, torch.Tensor], boxes: Sequence[torch.Tensor],
             image_sizes: list[tuple[int, int]]) -> torch.Tensor:
    """RoIAlign maps (N, C, 7, 7) for given boxes, e.g. union boxes (Eq. 13)."""
    out: torch.Tensor = det.roi_heads.box_roi_pool(features, list(boxes), image_sizes)
    return out


def feature_dim(det: FasterRCNN) -> int:
    """The width d of f_i (the box head's representation size)."""
    head: nn.Module = det.roi_heads.box_head
    fc7 = getattr(head, "fc7", None)
    if isinstance(fc7, nn.Linear):
        return int(fc7.out_features)
    raise InputError("detector", "unexpected box head: cannot tell the feature width")


def pool_channels(det: FasterRCNN) -> int:
    return int(det.backbone.out_channels)
