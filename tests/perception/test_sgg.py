"""perception.model.sgg: predicate loss weights and the label of a pair with several predicates."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from perception.model.sgg import ModelConfig, SceneGraphModel, relation_weights  # noqa: E402
from perception.model.train import small_config  # noqa: E402


def test_relation_weights_are_inverse_frequency_to_the_power_alpha() -> None:
    w = relation_weights(np.array([100, 25, 4, 0]), 0.5)
    assert w[0] == 1.0  # background
    assert w[1:].tolist() == pytest.approx([1.0, 2.0, 5.0, 10.0])  # an absent predicate counts as 1
    assert relation_weights(np.array([100, 25, 4, 1]), 0.0).tolist() == [1.0] * 5


def _model() -> SceneGraphModel:
    cfg: ModelConfig = small_config("t", "d", steps=1).model
    return SceneGraphModel(cfg)


def test_a_pair_with_several_predicates_takes_its_rarest_once_counts_are_set() -> None:
    torch.set_num_threads(1)
    model = _model()
    # pair (0, 1) is near (predicate 2) and occluded (predicate 0); near is far more frequent
    relations = torch.tensor([[0, 1, 2], [0, 1, 0], [1, 2, 2]])
    seen = set()
    for seed in range(8):
        pairs, labels = model._sample_pairs(relations, 3, torch.Generator().manual_seed(seed))
        seen.add(int(labels[(pairs[:, 0] == 0) & (pairs[:, 1] == 1)][0]))
    assert seen == {1, 3}  # at random: either label (1-based)
    model.pair_label_counts.copy_(torch.tensor([10.0, 50.0, 900.0, 80.0]))
    for seed in range(8):
        pairs, labels = model._sample_pairs(relations, 3, torch.Generator().manual_seed(seed))
        assert int(labels[(pairs[:, 0] == 0) & (pairs[:, 1] == 1)][0]) == 1  # occluded, the rarest
        assert int(labels[(pairs[:, 0] == 1) & (pairs[:, 1] == 2)][0]) == 3  # a single predicate stays
    assert "pair_label_counts" not in model.state_dict()  # a training setting, not a weight
