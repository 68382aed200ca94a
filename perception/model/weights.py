"""Putting a model's weights in place: tensor files read as data only, user weights loaded into a
model, and the torch device it runs on (shared by training and prediction).

Every ``.pt`` the project reads goes through :func:`load_tensor_file`: ``torch.load`` with
``weights_only=True``, which unpickles tensors, containers and plain values and refuses any other
object, so a file cannot run code when it is loaded (docs/threat-model.md, "Model files and images").
"""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import torch

from agrilogic.errors import InputError
from perception.digest import MAX_CHECKPOINT_BYTES, read_bounded
from perception.model.packing import is_packed, unpack_state
from perception.model.sgg import SceneGraphModel


def first_line(exc: BaseException, limit: int = 160) -> str:
    """An exception's message as one short line (torch's are many lines long)."""
    text = next((line.strip() for line in str(exc).splitlines() if line.strip()), type(exc).__name__)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def load_tensor_file(source: bytes | Path, where: str) -> object:
    """A ``.pt`` file's content, loaded as data only (``weights_only=True``).

    Args:
        source: the file's bytes (already read and checked), or its path (read bounded here).

    Raises:
        InputError: unreadable, truncated, not a torch file, or holding an object that is not data
            (a pickled callable: loading it would run code).
    """
    data = source if isinstance(source, bytes) else read_bounded(source, MAX_CHECKPOINT_BYTES, "weights file")
    try:
        with warnings.catch_warnings():  # torch warns in many lines about odd pickles: the error says it in one
            warnings.simplefilter("ignore")
            return torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many kinds (UnpicklingError, RuntimeError, EOFError...) for a bad file
        raise InputError(where, _torch_reason(exc)) from None


def _torch_reason(exc: BaseException) -> str:
    """One line for a failed ``torch.load`` (torch's own message runs to a dozen lines)."""
    text = str(exc)
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    detail = None
    if "WeightsUnpickler error:" in text:  # torch's own reason, between its advice paragraphs
        detail = " ".join(text.split("WeightsUnpickler error:", 1)[1].split("Check the documentation", 1)[0].split())
    if detail and "Unsupported global" in detail:
        name = detail.split("GLOBAL", 1)[1].split()[0] if "GLOBAL" in detail else "?"
        return (f"holds a pickled object that is not tensor data ({name}); refused: loading it could run code "
                "(model files are read as data only, weights_only=True)")
    reason = detail or (lines[0] if lines else type(exc).__name__)
    reason = reason if len(reason) <= 160 else reason[:157] + "..."
    return f"cannot read weights: not a readable torch file ({type(exc).__name__}: {reason})"


def load_state_into(module: torch.nn.Module, state: object, where: str, strict: bool = True) -> None:
    """``module.load_state_dict(state)``, a mismatch as one line (torch's message lists every key).

    Raises:
        InputError: not a state dict, or its tensors do not fit the module (another backbone or size).
    """
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor) for v in state.values()):
        raise InputError(where, "the checkpoint's model is not a state dict of tensors")
    own = module.state_dict()
    missing = [k for k in own if k not in state]
    unexpected = [k for k in state if k not in own]
    wrong = [k for k in own if k in state and tuple(state[k].shape) != tuple(own[k].shape)]
    if (strict and (missing or unexpected)) or wrong:
        example = (wrong or missing or unexpected)[0]
        raise InputError(where, f"the weights do not fit the configured model (another backbone or size?): "
                                f"{len(missing)} missing, {len(unexpected)} unexpected, {len(wrong)} of another "
                                f"shape, e.g. {example[:80]!r}")
    try:
        module.load_state_dict(state, strict=strict)
    except (RuntimeError, ValueError, TypeError) as exc:
        raise InputError(where, f"the weights do not load ({first_line(exc)})") from None


def pick_device(name: str = "auto") -> torch.device:
    """``auto``: the first CUDA device when there is one, else the CPU."""
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(name)
    except RuntimeError:
        raise InputError("device", f"unknown device {name!r} (auto, cpu, cuda, cuda:1 ...)") from None
    if device.type == "cuda":  # checked here: torch's own message comes from deep inside the first .to()
        count = torch.cuda.device_count() if torch.cuda.is_available() else 0
        if count == 0:
            raise InputError("device", f"{name!r}: no CUDA device on this machine (use cpu or auto)")
        if device.index is not None and device.index >= count:
            raise InputError("device", f"{name!r}: this machine has {count} CUDA device(s), cuda:0 .. "
                                       f"cuda:{count - 1}")
    elif device.type != "cpu":
        raise InputError("device", f"{name!r}: not a device this command runs on (auto, cpu, cuda, cuda:1 ...)")
    return device


def load_weights(model: SceneGraphModel, path: str | Path) -> int:
    """Load user weights into ``model``; returns how many tensors were loaded.

    Raises:
        InputError: unreadable file, or no tensor in it fits this model.
    """
    p = Path(path)
    if not p.exists():
        raise InputError(str(p), "weights file not found")
    state = load_tensor_file(p, str(p))
    if is_packed(state):  # a shipped model's file (perception/model/packing.py)
        state = unpack_state(state)
    if isinstance(state, dict) and "model" in state and isinstance(state["model"], dict):
        state = state["model"]
    if not isinstance(state, dict):
        raise InputError(str(p), "not a state dict")
    for target_module in (model, model.detector):
        own = target_module.state_dict()
        fit = {k: v for k, v in state.items()
               if k in own and isinstance(v, torch.Tensor) and v.shape == own[k].shape}
        if len(fit) >= max(1, len(state) // 2):
            load_state_into(target_module, fit, str(p), strict=False)
            return len(fit)
    raise InputError(str(p), "no tensor in this file fits the model (backbone or class count differ?)")
