"""Weights and devices: the torch device by name, and user weights that cannot be loaded."""

from __future__ import annotations

from pathlib import Path

import pytest

torch = pytest.importorskip("torch")

from agrilogic.errors import InputError  # noqa: E402
from perception.model.weights import load_weights, pick_device  # noqa: E402


def test_pick_device_by_name() -> None:
    assert pick_device("cpu") == torch.device("cpu")
    assert pick_device("auto").type in ("cpu", "cuda")
    with pytest.raises(InputError, match="unknown device"):
        pick_device("abacus")


def test_unreadable_weights_are_input_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="weights file not found"):
        load_weights(None, tmp_path / "none.pt")  # type: ignore[arg-type]
    torch.save([1, 2, 3], tmp_path / "list.pt")
    with pytest.raises(InputError, match="not a state dict"):
        load_weights(None, tmp_path / "list.pt")  # type: ignore[arg-type]
    (tmp_path / "junk.pt").write_bytes(b"not a torch file")
    with pytest.raises(InputError, match="cannot read weights"):
        load_weights(None, tmp_path / "junk.pt")  # type: ignore[arg-type]
