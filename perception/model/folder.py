"""Opening a model folder: digests checked, the configuration validated, the weights read as data.

:func:`open_model_folder` does everything short of building the network: it reads
``config.json`` and ``checkpoint.pt`` once each, checks their sha256 against the folder's digests
(:func:`perception.shipped.expected_digests`: the code's for a shipped model, ``digest.json`` for
any other), parses the configuration into a :class:`~perception.model.sgg.ModelConfig` whose every
field has its declared type and a bounded value, and loads the weights with ``weights_only=True``.
A damaged or foreign folder (no ``train`` key, not JSON, truncated, another backbone's
weights, a flipped byte) is one :class:`~agrilogic.errors.InputError` line, exit 2.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields, is_dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import torch

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

from agrilogic.errors import InputError
from agrilogic.jsonio import JsonObject
from perception.digest import CHECKPOINT, CONFIG, MAX_CHECKPOINT_BYTES, MAX_CONFIG_BYTES, read_verified
from perception.model.packing import is_packed, unpack_state
from perception.model.sgg import ModelConfig
from perception.model.weights import first_line, load_tensor_file
from perception.shipped import expected_digests

#: The largest integer a model configuration may hold (a width, a count, a size in pixels).
MAX_CONFIG_INT = 8192


@dataclass(frozen=True)
class ModelFolder:
    """A checked model folder, before the network is built.

    Attributes:
        folder: where it is.
        meta: the parsed ``config.json``.
        config: the network's configuration (``meta["train"]["model"]``).
        state: the model's float state dict, or None when the folder holds no ``checkpoint.pt``.
    """

    folder: Path
    meta: JsonObject
    config: ModelConfig
    state: dict[str, torch.Tensor] | None


def _check_value(value: object, annotation: str, where: str) -> None:
    kinds = {part.strip() for part in annotation.split("|")}
    if value is None and "None" in kinds:
        return
    if "bool" in kinds:
        ok = isinstance(value, bool)
    elif "int" in kinds:
        ok = isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= MAX_CONFIG_INT
    elif "float" in kinds:
        ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value) \
            and 0.0 <= value <= MAX_CONFIG_INT
    elif "str" in kinds:
        ok = isinstance(value, str) and len(value) <= 100
    else:
        ok = True
    if not ok:
        raise InputError(where, f"{str(value)[:40]!r} is not a {annotation} in [0, {MAX_CONFIG_INT}]")


def _check_fields(cls: type[DataclassInstance], raw: object, where: str) -> None:
    if not isinstance(raw, dict):
        raise InputError(where, f"expected an object, got {type(raw).__name__}")
    known = {f.name: f for f in fields(cls)}
    for key, value in raw.items():
        if key not in known:
            raise InputError(where, f"unknown setting {str(key)[:40]!r} (known: {', '.join(known)})")
        f = known[key]
        nested = f.default_factory() if callable(f.default_factory) else None
        if nested is not None and is_dataclass(nested) and not isinstance(nested, type):  # a config instance
            _check_fields(type(nested), value, f"{where}.{key}")
        else:
            _check_value(value, str(f.type), f"{where}.{key}")


def model_config(meta: object, where: str) -> ModelConfig:
    """The network configuration of a parsed ``config.json`` (``train.model``), every field checked.

    Raises:
        InputError: no ``train.model`` object, an unknown setting, a value of the wrong type or out
            of range, or an unknown backbone or norm.
    """
    train = meta.get("train") if isinstance(meta, dict) else None
    raw = train.get("model") if isinstance(train, dict) else None
    if not isinstance(raw, dict):
        raise InputError(where, "not a model configuration (no 'train': {'model': {...}} object; "
                                "train a model with 'agrilogic sgg train')")
    _check_fields(ModelConfig, raw, f"{where}: train.model")
    try:
        return ModelConfig.from_json(raw)
    except InputError as exc:
        raise InputError(where, f"train.model: {exc.one_line()}") from None
    except (TypeError, ValueError) as exc:
        raise InputError(where, f"train.model: {first_line(exc)}") from None


def model_state(content: object, where: str) -> dict[str, torch.Tensor]:
    """The float state dict inside a loaded checkpoint (a training run's, a bare one or a packed one).

    Raises:
        InputError: none of these shapes, or a packed file that does not unpack.
    """
    if is_packed(content):
        try:
            return unpack_state(content)
        except (KeyError, AttributeError, TypeError, RuntimeError, ValueError) as exc:
            raise InputError(where, f"a damaged packed checkpoint ({type(exc).__name__}: {first_line(exc)})") from None
    state = content.get("model", content) if isinstance(content, dict) else None
    if not isinstance(state, dict) or not state or not all(
            isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in state.items()):
        raise InputError(where, "not a model checkpoint (expected a state dict of tensors, or {'model': ...})")
    return state


def model_paths(checkpoint: str | Path) -> tuple[Path, Path]:
    """(the folder, its ``checkpoint.pt``) of a folder or of its ``checkpoint.pt``."""
    p = Path(checkpoint).expanduser()
    folder = p if p.is_dir() else p.parent
    return folder, folder / CHECKPOINT


def open_model_folder(checkpoint: str | Path) -> ModelFolder:
    """Check and read a model folder (module docstring); builds no network.

    Raises:
        InputError: one line for every way the folder can be unusable.
    """
    folder, ckpt = model_paths(checkpoint)
    if not (folder / CONFIG).is_file():
        raise InputError(str(folder), f"not a model folder (no {CONFIG}); train one with 'agrilogic sgg train'")
    want = expected_digests(folder)
    where = str(folder / CONFIG)
    text = read_verified(folder / CONFIG, want, MAX_CONFIG_BYTES, "configuration")
    try:
        meta = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        raise InputError(where, "not a JSON configuration") from None
    config = model_config(meta, where)
    state = None
    if ckpt.exists() or CHECKPOINT in want:
        data = read_verified(ckpt, want, MAX_CHECKPOINT_BYTES, "weights")
        state = model_state(load_tensor_file(data, str(ckpt)), str(ckpt))
    return ModelFolder(folder, meta, config, state)


__all__ = ["MAX_CONFIG_INT", "ModelFolder", "model_config", "model_paths", "model_state", "open_model_folder"]
