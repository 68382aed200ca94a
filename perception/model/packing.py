"""A compact file format for a shipped model: large weight matrices in int8, the rest in fp16.

``pack_state`` keeps every floating tensor with at least :data:`MIN_QUANTIZED` elements and two or
more dimensions as int8 with one fp16 scale per output row (symmetric, scale = max |w| / 127 of the
row), every other floating tensor as fp16 and integer tensors as they are. ``unpack_state``
returns a plain float32 state dict. Weight-only per-row int8 changes each weight by at most half
a quantisation step (max |w| / 254 of its row); the shipped model's evaluation is computed on the
unpacked file itself, so its numbers include that effect.
"""

from __future__ import annotations

from typing import Any, TypedDict, TypeGuard

import torch

FORMAT = "agrilogic-int8-rows-v1"
MIN_QUANTIZED = 65536


class PackedTensor(TypedDict):
    """A large floating tensor packed: int8 rows and their fp16 scales."""

    int8: torch.Tensor
    scale: torch.Tensor


class PackedState(TypedDict):
    """:func:`pack_state`'s output (``format``: :data:`FORMAT`)."""

    format: str
    model: dict[str, torch.Tensor | PackedTensor]


def pack_state(state: dict[str, torch.Tensor]) -> PackedState:
    """The state dict in the packed form (see the module docstring)."""
    out: dict[str, torch.Tensor | PackedTensor] = {}
    for key, value in state.items():
        if not value.is_floating_point():
            out[key] = value
        elif value.dim() >= 2 and value.numel() >= MIN_QUANTIZED:
            rows = value.float().reshape(value.shape[0], -1)
            scale = rows.abs().amax(dim=1).clamp_min(1e-12) / 127.0
            q = torch.round(rows / scale[:, None]).clamp(-127, 127).to(torch.int8)
            out[key] = {"int8": q.reshape(value.shape), "scale": scale.half()}
        else:
            out[key] = value.half()
    return {"format": FORMAT, "model": out}


def is_packed(state: object) -> TypeGuard[dict[str, Any]]:
    return isinstance(state, dict) and state.get("format") == FORMAT


def unpack_state(packed: dict[str, Any]) -> dict[str, torch.Tensor]:
    """A float32 state dict from :func:`pack_state`'s output."""
    out: dict[str, torch.Tensor] = {}
    for key, value in packed["model"].items():
        if isinstance(value, dict):
            q = value["int8"]
            scale = value["scale"].float().reshape(-1, *([1] * (q.dim() - 1)))
            out[key] = q.float() * scale
        else:
            out[key] = value.float() if value.is_floating_point() else value
    return out
