"""The ImageNet-pretrained EfficientNet-Lite0 trunk: offline weights, frozen parts, FPN taps."""

from __future__ import annotations

import socket

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("efficientnet_lite_pytorch")

from perception.model.efficientnet import TAP_CHANNELS, EfficientNetFPN, EfficientNetTrunk, pretrained_path  # noqa: E402


@pytest.fixture()
def no_network(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*_a: object, **_k: object) -> None:
        raise AssertionError("the backbone tried to open a network connection")

    monkeypatch.setattr(socket.socket, "connect", refuse)


def test_pretrained_weights_load_offline_and_give_the_same_features_twice(no_network: None) -> None:
    torch.set_num_threads(1)
    trunk = EfficientNetTrunk(pretrained=True).eval()
    state = torch.load(pretrained_path(), map_location="cpu", weights_only=True)
    # the stem's convolution is the ImageNet one, not a fresh initialisation
    assert torch.equal(trunk.stem[0].weight, state["_conv_stem.weight"])
    x = torch.rand(1, 3, 96, 160)
    a, b = trunk(x), trunk(x)
    assert [v.shape[1] for v in a.values()] == list(TAP_CHANNELS)
    assert [tuple(v.shape[-2:]) for v in a.values()] == [(12, 20), (6, 10), (3, 5)]  # strides 8, 16, 32
    assert all(torch.equal(a[k], b[k]) for k in a)
    untrained = EfficientNetTrunk(pretrained=False).eval()
    assert not torch.allclose(untrained(x)["2"], a["2"])


def test_frozen_blocks_take_no_gradient_and_the_cached_path_matches() -> None:
    torch.set_num_threads(1)
    fpn = EfficientNetFPN(out_channels=32, pretrained=False, frozen_blocks=11).eval()
    trunk = fpn.body
    assert not any(p.requires_grad for p in trunk.stem.parameters())
    assert not any(p.requires_grad for b in trunk.blocks[:11] for p in b.parameters())
    assert all(p.requires_grad for b in trunk.blocks[11:] for p in b.parameters())
    x = torch.rand(1, 3, 64, 96)
    direct = fpn(x)
    cached = {k: v.half() for k, v in trunk.frozen(x).items()}  # what the training cache keeps
    assert set(cached) == {"0", "1"}  # the last frozen block is the stride-16 tap: kept once
    via = fpn.from_cached({k: v.float() for k, v in cached.items()})
    assert set(direct) == set(via) == {"0", "1", "2", "pool"}
    for k in direct:
        assert torch.allclose(direct[k], via[k], atol=0.05, rtol=0.05)
    with pytest.raises(Exception, match="frozen_blocks"):
        EfficientNetTrunk(pretrained=False, frozen_blocks=17)
