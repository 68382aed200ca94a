"""Putting a model's weights in place: user weights loaded into a model, and the torch device
it runs on (shared by training and prediction)."""

from __future__ import annotations

from pathlib import Path

import torch

from agrilogic.errors import InputError
from perception.model.sgg import SceneGraphModel


def pick_device(name: str = "auto") -> torch.device:
    """``auto``: the first CUDA device when there is one, else the CPU."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        return torch.device(name)
    except RuntimeError:
        raise InputError("device", f"unknown device {name!r} (auto, cpu, cuda, cuda:1 ...)") from None


def load_weights(model: SceneGraphModel, path: str | Path) -> int:
    """Load user weights into ``model``; returns how many tensors were loaded.

    Raises:
        InputError: unreadable file, or no tensor in it fits this model.
    """
    p = Path(path)
    try:
        state = torch.load(p, map_location="cpu", weights_only=False)
    except FileNotFoundError:
        raise InputError(str(p), "weights file not found") from None
    except Exception as exc:  # torch raises many kinds for a bad file
        raise InputError(str(p), f"cannot read weights ({type(exc).__name__}: {exc})") from None
    if isinstance(state, dict) and "model" in state and isinstance(state["model"], dict):
        state = state["model"]
    if not isinstance(state, dict):
        raise InputError(str(p), "not a state dict")
    for target_module in (model, model.detector):
        own = target_module.state_dict()
        fit = {k: v for k, v in state.items() if k in own and getattr(v, "shape", None) == own[k].shape}
        if len(fit) >= max(1, len(state) // 2):
            target_module.load_state_dict(fit, strict=False)
            return len(fit)
    raise InputError(str(p), "no tensor in this file fits the model (backbone or class count differ?)")
