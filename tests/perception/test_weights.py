"""Weights and devices: the torch device by name, and user weights that cannot be loaded."""

from __future__ import annotations

from pathlib import Path

import pytest

torch = pytest.importorskip("torch")

from agrilogic.errors import InputError  # noqa: E402
from perception.model.weights import load_tensor_file, load_weights, pick_device  # noqa: E402


def test_pick_device_by_name() -> None:
    assert pick_device("cpu") == torch.device("cpu")
    assert pick_device("auto").type in ("cpu", "cuda")
    with pytest.raises(InputError, match="unknown device"):
        pick_device("abacus")


def test_a_device_this_machine_lacks_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(torch.cuda, "is_available", lambda: False)
    with pytest.raises(InputError, match=r"device: 'cuda': no CUDA device on this machine"):
        pick_device("cuda")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    monkeypatch.setattr(torch.cuda, "device_count", lambda: 1)
    assert pick_device("cuda:0") == torch.device("cuda:0")
    with pytest.raises(InputError, match=r"'cuda:3': this machine has 1 CUDA device"):
        pick_device("cuda:3")
    with pytest.raises(InputError, match="not a device this command runs on"):
        pick_device("meta")


def test_unreadable_weights_are_input_errors(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="weights file not found"):
        load_weights(None, tmp_path / "none.pt")  # type: ignore[arg-type]
    torch.save([1, 2, 3], tmp_path / "list.pt")
    with pytest.raises(InputError, match="not a state dict"):
        load_weights(None, tmp_path / "list.pt")  # type: ignore[arg-type]
    (tmp_path / "junk.pt").write_bytes(b"not a torch file")
    with pytest.raises(InputError, match="cannot read weights: not a readable torch file"):
        load_weights(None, tmp_path / "junk.pt")  # type: ignore[arg-type]


class _RunsCode:
    """A pickle whose loading calls ``open(marker, "w")``: what a hostile ``.pt`` does."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[object, tuple[str, str]]:
        return (open, (str(self.marker), "w"))


def test_a_weights_file_that_would_run_code_is_refused_and_runs_nothing(tmp_path: Path) -> None:
    marker = tmp_path / "ran"
    torch.save({"model": {"w": torch.zeros(2)}, "x": _RunsCode(marker)}, tmp_path / "evil.pt")
    with pytest.raises(InputError, match="refused: loading it could run code") as exc:
        load_weights(None, tmp_path / "evil.pt")  # type: ignore[arg-type]
    assert not marker.exists()
    assert "\n" not in exc.value.one_line() and len(exc.value.one_line()) < 400
    content = load_tensor_file(tmp_path / "list.pt" if (tmp_path / "list.pt").exists() else _saved(tmp_path), "x")
    assert content == [1, 2, 3]


def _saved(tmp_path: Path) -> Path:
    torch.save([1, 2, 3], tmp_path / "list.pt")
    return tmp_path / "list.pt"


def test_a_torch_error_is_one_short_line(tmp_path: Path) -> None:
    import pickle

    buf = pickle.dumps([1, 2])  # protocol 4: torch warns in many lines before it fails
    for data in (b"", b"not a torch file", buf, b"PK\x03\x04" + b"\x00" * 40):
        with pytest.raises(InputError) as exc:
            load_tensor_file(data, "w.pt")
        line = exc.value.one_line()
        assert line.startswith("w.pt: ") and len(line) < 300
