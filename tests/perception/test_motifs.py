"""Motifs context and relation head: shapes, left-to-right ordering, the frequency bias term."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from perception.model.motifs import MotifsConfig, ObjectContext, RelationHead, box_info  # noqa: E402

CFG = MotifsConfig(hidden=16, embed=8, pos=8, pair=32)


def setup_module() -> None:
    torch.manual_seed(0)
    torch.set_num_threads(1)


def test_context_is_independent_of_input_order():
    ctx = ObjectContext(feat_dim=12, num_classes=5, cfg=CFG).eval()
    feats, logits = torch.randn(3, 12), torch.randn(3, 5)
    boxes = torch.tensor([[50.0, 0, 60, 10], [0, 0, 10, 10], [20, 0, 30, 10]])
    c, d, dec, used = ctx(feats, logits, boxes, (100, 100))
    assert c.shape == (3, 32) and d.shape == (3, 32) and dec.shape == (3, 5)
    assert used.min() >= 1  # decoded labels are never background
    perm = torch.tensor([2, 0, 1])
    c2, d2, _, used2 = ctx(feats[perm], logits[perm], boxes[perm], (100, 100))
    assert torch.allclose(c2, c[perm], atol=1e-6) and torch.allclose(d2, d[perm], atol=1e-6)
    assert torch.equal(used2, used[perm])
    gt = torch.tensor([1, 2, 3])
    _, _, _, given = ctx(feats, logits, boxes, (100, 100), labels=gt, decode=False)  # PredCls
    assert torch.equal(given, gt)
    assert box_info(boxes, 100, 100)[1].tolist() == pytest.approx([0, 0, 0.1, 0.1, 0.05, 0.05, 0.1, 0.1, 0.01])


def test_relation_head_adds_the_frequency_bias():
    bias = np.zeros((4, 4, 5))
    bias[0, 1] = [0, 9, 0, 0, 0]  # fruit -> leaf: "occluded" strongly preferred
    head = RelationHead(32, 8, 7, 4, 4, bias, CFG).eval()
    with torch.no_grad():
        head.w_r.weight.zero_()
        head.w_r.bias.zero_()
        boxes = torch.tensor([[0.0, 0, 10, 10], [5, 0, 20, 10]])
        pairs = torch.tensor([[0, 1], [1, 0]])
        masks = head.masks(boxes, pairs, (20, 20))
        assert masks.shape == (2, 2, 27, 27) and masks[0, 0, 0, 0] == 1 and masks[0, 0, 26, 26] == 0
        logits = head(torch.randn(2, 32), torch.randn(2, 8, 7, 7), masks, pairs, torch.tensor([1, 2]))
    assert logits.shape == (2, 5)
    assert logits[0].tolist() == pytest.approx([0, 9, 0, 0, 0])  # only beta_{fruit, leaf} is left
    assert logits[1].tolist() == pytest.approx([0, 0, 0, 0, 0])
