"""perception.model.packing: int8 rows for large matrices, fp16 for the rest, and back."""

from __future__ import annotations

import pytest

torch = pytest.importorskip("torch")

from perception.model.packing import MIN_QUANTIZED, is_packed, pack_state, unpack_state  # noqa: E402


def test_pack_and_unpack_round_trip_within_half_a_step() -> None:
    g = torch.Generator().manual_seed(0)
    big = torch.randn(512, MIN_QUANTIZED // 256, generator=g)
    state = {"big": big, "small": torch.randn(7, generator=g), "steps": torch.tensor([3])}
    packed = pack_state(state)
    assert is_packed(packed) and not is_packed(state)
    assert packed["model"]["big"]["int8"].dtype == torch.int8
    assert packed["model"]["small"].dtype == torch.float16 and packed["model"]["steps"].dtype == torch.int64
    back = unpack_state(packed)
    assert set(back) == set(state) and back["big"].dtype == torch.float32
    step = big.abs().amax(dim=1, keepdim=True) / 127.0
    assert bool(((back["big"] - big).abs() <= 0.5 * step * 1.01 + 1e-3).all())
    assert torch.allclose(back["small"], state["small"], atol=1e-2) and back["steps"].tolist() == [3]
