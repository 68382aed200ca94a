"""Fuzzing model folders and images in-process: at least 500 generated documents of each kind per run, each
through the functions the commands call, under the CLI's own error mapping (:func:`run_command`).

One property, over every document: no internal error (exit 3); every outcome is a result (exit 0) or one
line (exit 2). A model folder is a seeded mutation of a small sealed folder (config.json, checkpoint.pt,
digest.json: a value of the wrong type, a flipped byte, a truncation, a pickle that would run code, a
re-sealed digest so that most mutations reach the parser and the unpickler); an image is a seeded mutation
of a small PNG, JPEG, GIF or BMP (a declared size patched to 0, 20000 or 2^31 - 1, a flipped byte, a
truncation, a compressed bomb), plus 16-bit depth PNGs and .npy arrays. Seeds are fixed: the same
documents every run.
"""

from __future__ import annotations

import io
import json
import random
import struct
import zlib
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from PIL import Image

from agrilogic.cli.exit_codes import run_command
from motion.depth import load_depth_image
from perception.image_io import read_rgb

torch = pytest.importorskip("torch")

from perception.digest import sha256_hex  # noqa: E402
from perception.model.folder import open_model_folder  # noqa: E402
from perception.model.train import small_config  # noqa: E402

MODEL_DOCUMENTS = 520
IMAGE_DOCUMENTS = 520
DEPTH_DOCUMENTS = 200
HOSTILE_VALUES: list[Any] = [None, True, -1, 0, 2**31, 10**30, 1e308, -0.0, "", "x" * 200, "\x00", [], {}, [[[1]]],
                             "efficientnet_lite0", "resnet50", "vgg", 0.5, {"a": {"b": {"c": 1}}}]


class _RunsCode:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self) -> tuple[object, tuple[str, str]]:
        return (open, (str(self.marker), "w"))


def _torch_bytes(obj: Any) -> bytes:
    buf = io.BytesIO()
    torch.save(obj, buf)
    return buf.getvalue()


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(node, dict):
        for k, v in node.items():
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for k, v in enumerate(node):
            out += _paths(v, (*prefix, k))
    return out


def _set(node: Any, path: tuple[Any, ...], value: Any) -> Any:
    if not path:
        return value
    node[path[0]] = _set(node[path[0]], path[1:], value)
    return node


def _flip(data: bytes, rng: random.Random, n: int = 1) -> bytes:
    out = bytearray(data)
    for _ in range(n):
        if out:
            out[rng.randrange(len(out))] ^= 1 << rng.randrange(8)
    return bytes(out)


def _mutated_config(base: dict[str, Any], rng: random.Random) -> bytes:
    kind = rng.randrange(6)
    doc = json.loads(json.dumps(base))
    if kind == 0:  # one value of the wrong type (or out of range) anywhere in the document
        path = rng.choice(_paths(doc)[1:])
        doc = _set(doc, path, rng.choice(HOSTILE_VALUES))
    elif kind == 1:  # a key removed
        path = rng.choice([p for p in _paths(doc)[1:] if isinstance(p[-1], str)])
        parent = doc
        for k in path[:-1]:
            parent = parent[k]
        del parent[path[-1]]
    elif kind == 2:  # an unknown key
        model = doc["train"]["model"]
        rng.choice([model, model["detector"], model["motifs"]])[f"extra{rng.randrange(9)}"] = 1
    elif kind == 3:
        return _flip(json.dumps(doc).encode(), rng, rng.randrange(1, 4))
    elif kind == 4:
        text = json.dumps(doc).encode()
        return text[: rng.randrange(len(text))]
    else:
        return json.dumps(rng.choice([[], "x", 1, None, {"train": []}, {"train": {"model": []}}])).encode()
    return json.dumps(doc).encode()


def _mutated_checkpoint(base: bytes, rng: random.Random, marker: Path) -> bytes:
    kind = rng.randrange(6)
    if kind == 0:
        return _flip(base, rng, rng.randrange(1, 6))
    if kind == 1:
        return base[: rng.randrange(len(base))]
    if kind == 2:
        return _torch_bytes({"model": {"w": torch.zeros(2)}, "hook": _RunsCode(marker)})
    if kind == 3:
        return _torch_bytes(rng.choice([[1, 2], "text", {"model": "x"}, {"model": {"w": [1.0]}}, {},
                                        {"format": "agrilogic-int8-rows-v1", "model": {"w": {"int8": 1}}},
                                        {"model": {1: torch.zeros(1)}}]))
    if kind == 4:
        return bytes(rng.randrange(256) for _ in range(rng.randrange(64)))
    return base


@pytest.fixture(scope="module")
def base_folder() -> tuple[dict[str, Any], bytes]:
    cfg = small_config("fuzz", "data", steps=1, min_size=96, max_size=128)
    return {"train": cfg.to_json()}, _torch_bytes({"model": {"w": torch.zeros(4, 4)}, "step": 1})


def test_generated_model_folders_never_give_an_internal_error(tmp_path: Path, base_folder: tuple[dict[str, Any], bytes],
                                                              capsys: pytest.CaptureFixture[str]) -> None:
    config, checkpoint = base_folder
    folder, marker = tmp_path / "m", tmp_path / "ran"
    folder.mkdir()
    rng = random.Random(31)
    outcomes: Counter[int] = Counter()
    for n in range(MODEL_DOCUMENTS):
        cfg_bytes = _mutated_config(config, rng) if rng.random() < 0.5 else json.dumps(config).encode()
        ckpt_bytes = _mutated_checkpoint(checkpoint, rng, marker) if rng.random() < 0.6 else checkpoint
        (folder / "config.json").write_bytes(cfg_bytes)
        (folder / "checkpoint.pt").write_bytes(ckpt_bytes)
        digest: Any = {"checkpoint.pt": sha256_hex(ckpt_bytes), "config.json": sha256_hex(cfg_bytes)}
        roll = rng.random()
        if roll < 0.1:
            digest = rng.choice([[], "x", {"config.json": "0" * 64}, {"checkpoint.pt": 1, "config.json": 2},
                                 {**digest, "other": "0" * 64}])
        elif roll < 0.2:
            digest = {k: sha256_hex(v.encode()) for k, v in digest.items()}  # a stale digest
        digest_text = json.dumps(digest).encode()
        if roll > 0.97:
            digest_text = digest_text[: len(digest_text) // 2]
        (folder / "digest.json").write_bytes(digest_text)
        if roll > 0.95 and n % 2:
            (folder / "digest.json").unlink()
        code = run_command(lambda: 0 if open_model_folder(folder) else 1)
        assert code != 3, (n, capsys.readouterr().err)
        outcomes[code] += 1
    capsys.readouterr()
    assert not marker.exists()  # no document ran code
    assert sum(outcomes.values()) >= 500 and outcomes[0] >= 50 and outcomes[2] >= 200, outcomes


def _image_bytes(rng: random.Random) -> tuple[bytes, str]:
    fmt = rng.choice(["PNG", "PNG", "JPEG", "JPEG", "GIF", "BMP"])
    mode = rng.choice(["RGB", "L", "RGBA", "P", "I;16"] if fmt == "PNG" else ["RGB", "L"])
    size = (rng.randint(1, 48), rng.randint(1, 48))
    image = Image.new("RGB", size, tuple(rng.randrange(256) for _ in range(3))).convert(
        mode if mode != "I;16" else "I")
    if mode == "I;16":
        image = Image.fromarray(np.full(size[::-1], rng.randrange(65536), np.uint16))
    buf = io.BytesIO()
    image.save(buf, format=fmt)
    return buf.getvalue(), fmt


def _patched_size(data: bytes, fmt: str, rng: random.Random) -> bytes:
    w, h = rng.choice([(0, 5), (20000, 20000), (2**31 - 1, 1), (4097, 4096), (16385, 2), (4096, 4096), (1, 0)])
    out = bytearray(data)
    if fmt == "PNG":
        out[16:24] = struct.pack(">II", w, h)
        return bytes(out)
    if fmt == "JPEG":
        at = data.find(b"\xff\xc0")
        if at > 0:
            out[at + 5:at + 9] = struct.pack(">HH", min(h, 65535), min(w, 65535))
        return bytes(out)
    return _flip(data, rng, 2)


def _mutated_image(rng: random.Random) -> bytes:
    data, fmt = _image_bytes(rng)
    kind = rng.randrange(7)
    if kind == 0:
        return _patched_size(data, fmt, rng)
    if kind == 1:
        return _flip(data, rng, rng.randrange(1, 8))
    if kind == 2:
        return data[: rng.randrange(len(data))]
    if kind == 3:  # a PNG whose IDAT inflates to far more than its declared size
        ihdr = struct.pack(">IIBBBBB", rng.randint(1, 64), rng.randint(1, 64), 8, 2, 0, 0, 0)
        chunk = [struct.pack(">I", len(b)) + k + b + struct.pack(">I", zlib.crc32(k + b) & 0xFFFFFFFF)
                 for k, b in ((b"IHDR", ihdr), (b"IDAT", zlib.compress(b"\x00" * (1 << 20))), (b"IEND", b""))]
        return b"\x89PNG\r\n\x1a\n" + b"".join(chunk)
    if kind == 4:
        return bytes(rng.randrange(256) for _ in range(rng.randrange(40)))
    return data


def test_generated_images_never_give_an_internal_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rng = random.Random(9)
    outcomes: Counter[int] = Counter()
    path = tmp_path / "image"
    for n in range(IMAGE_DOCUMENTS):
        path.write_bytes(_mutated_image(rng))
        code = run_command(lambda: 0 if read_rgb(path).ndim == 3 else 1)
        assert code != 3, (n, capsys.readouterr().err)
        outcomes[code] += 1
    capsys.readouterr()
    assert sum(outcomes.values()) >= 500 and outcomes[0] >= 100 and outcomes[2] >= 100, outcomes


def test_generated_depth_files_never_give_an_internal_error(tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str]) -> None:
    rng = random.Random(24)
    outcomes: Counter[int] = Counter()
    for n in range(DEPTH_DOCUMENTS):
        if rng.random() < 0.5:
            path = tmp_path / "d.png"
            buf = io.BytesIO()
            Image.fromarray(np.full((rng.randint(1, 32), rng.randint(1, 32)), 1500, np.uint16)).save(buf, "PNG")
            data = buf.getvalue()
            data = rng.choice([data, _patched_size(data, "PNG", rng), _flip(data, rng, 3), data[:40]])
        else:
            path = tmp_path / "d.npy"
            buf = io.BytesIO()
            np.save(buf, np.zeros((rng.randint(1, 16), rng.randint(1, 16)), rng.choice([np.float32, np.uint8])))
            data = rng.choice([buf.getvalue(), _flip(buf.getvalue(), rng, 2), buf.getvalue()[:70]])
        path.write_bytes(data)
        code = run_command(lambda: 0 if load_depth_image(path).ndim == 2 else 1)  # noqa: B023
        assert code != 3, (n, capsys.readouterr().err)
        outcomes[code] += 1
    capsys.readouterr()
    assert outcomes[0] >= 20 and outcomes[2] >= 20, outcomes
