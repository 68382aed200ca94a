"""The detector configurations: both backbones build untrained, with the paper's sizes and thin anchors."""

from __future__ import annotations

import pytest

torch = pytest.importorskip("torch")

from agrilogic.errors import InputError  # noqa: E402
from perception.model.detector import (  # noqa: E402
    ASPECT_RATIOS,
    DetectorConfig,
    build_detector,
    feature_dim,
    roi_features,
)


def test_sizes_and_checks():
    assert DetectorConfig(backbone="resnet50").sizes == (600, 1000)  # Table 1
    assert DetectorConfig().sizes == (320, 640)
    assert DetectorConfig(backbone="efficientnet_lite0").sizes == (360, 640)
    assert DetectorConfig(min_size=128, max_size=160).sizes == (128, 160)
    with pytest.raises(InputError, match="unknown backbone"):
        DetectorConfig(backbone="vgg16")
    with pytest.raises(InputError, match="unknown norm"):
        DetectorConfig(norm="layer")


@pytest.mark.parametrize("backbone", ["mobilenet_v3", "resnet50"])
def test_untrained_detector_and_roi_features(backbone):
    torch.set_num_threads(1)
    cfg = DetectorConfig(backbone=backbone, min_size=64, max_size=96, representation=128)
    det = build_detector(cfg).eval()
    assert det.rpn.anchor_generator.aspect_ratios[0] == ASPECT_RATIOS
    assert det.roi_heads.nms_thresh == 0.5 and det.roi_heads.score_thresh == 0.05
    assert det.roi_heads.box_predictor.cls_score.out_features == 5  # 4 classes + background
    with torch.no_grad():
        images, _ = det.transform([torch.rand(3, 64, 96)])
        feats = det.backbone(images.tensors)
        f, logits = roi_features(det, feats, [torch.tensor([[0.0, 0.0, 20.0, 30.0], [10.0, 5.0, 60.0, 40.0]])],
                                 images.image_sizes)
    assert f.shape == (2, feature_dim(det)) == (2, 128) and logits.shape == (2, 5)
