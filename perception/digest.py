"""A model folder's digests: the sha256 of its weights and of its configuration, checked before either is read.

A model folder holds ``checkpoint.pt`` (weights) and ``config.json`` (the configuration the
network is built from). Both shape what the model does, so both are covered:

* a shipped model's digests are written in the package's code (:data:`perception.shipped.SHIPPED_SHA256`),
  not in the folder beside the files, so replacing the files and a digest together does not pass;
* any other folder (a training run in the model cache, or a folder named by path) carries
  ``digest.json``, ``{"checkpoint.pt": SHA256, "config.json": SHA256}``, written by
  ``agrilogic sgg train`` with every checkpoint (or by ``agrilogic sgg seal DIR`` for a folder
  made otherwise). It catches a damaged or half-copied folder; it is not a signature: whoever can
  write the folder can write its digest too, and what such a folder can do is bounded by the
  loading itself (tensors only, never code: docs/threat-model.md, "Model files and images").

:func:`read_verified` reads a file once, bounded in size, and returns its bytes only when they
match, so what is checked is what is loaded. Torch-free: the campaign checks a model before it
imports torch.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Mapping
from pathlib import Path

from agrilogic.atomic import write_atomic
from agrilogic.errors import InputError

CHECKPOINT, CONFIG, DIGEST = "checkpoint.pt", "config.json", "digest.json"
#: The files a digest covers.
COVERED = (CHECKPOINT, CONFIG)
#: The largest ``config.json`` / ``digest.json`` read [bytes].
MAX_CONFIG_BYTES = 1 << 20
#: The largest ``checkpoint.pt`` read [bytes] (a ResNet-50 run with its optimizer state is ~0.5 GB).
MAX_CHECKPOINT_BYTES = 2 << 30
_HEX64 = re.compile(r"[0-9a-f]{64}")


class ModelFileError(InputError):
    """A model folder that cannot be used: missing, damaged, foreign or unverified files (exit 2)."""


def sha256_hex(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def read_bounded(path: Path, limit_bytes: int, what: str) -> bytes:
    """The bytes of ``path``, refused past ``limit_bytes``.

    Raises:
        ModelFileError: missing, not a file, unreadable or too large.
    """
    try:
        if not path.is_file():
            raise ModelFileError(str(path), f"the model's {what} is missing")
        size = path.stat().st_size
        if size > limit_bytes:
            raise ModelFileError(str(path), f"the model's {what} has {size:,} bytes; at most {limit_bytes:,} "
                                            "are read")
        with path.open("rb") as f:
            data = f.read(limit_bytes + 1)
    except OSError as exc:
        raise ModelFileError(str(path), f"cannot read the model's {what} ({exc.strerror})") from None
    if len(data) > limit_bytes:
        raise ModelFileError(str(path), f"the model's {what} grew past {limit_bytes:,} bytes while read")
    return data


def read_digest(folder: Path) -> dict[str, str]:
    """``folder/digest.json`` as {file name: sha256}; it must list ``config.json``.

    Raises:
        ModelFileError: no digest, not JSON, or not a mapping of covered names to sha256 digests.
    """
    path = folder / DIGEST
    if not path.is_file():
        raise ModelFileError(str(folder), f"no {DIGEST}: the folder's weights and configuration cannot be "
                                          f"checked (a run trained by 'agrilogic sgg train' has one; for a "
                                          f"folder you made and trust, write it with 'agrilogic sgg seal {folder}')")
    raw = read_bounded(path, MAX_CONFIG_BYTES, DIGEST)
    try:
        doc = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError):
        raise ModelFileError(str(path), "not a JSON digest file") from None
    if not isinstance(doc, dict) or CONFIG not in doc:
        raise ModelFileError(str(path), f"expected {{\"{CHECKPOINT}\": SHA256, \"{CONFIG}\": SHA256}}")
    for name, value in doc.items():
        if name not in COVERED or not isinstance(value, str) or not _HEX64.fullmatch(value):
            raise ModelFileError(str(path), f"entry {str(name)[:40]!r} is not a covered file with a sha256 digest")
    return dict(doc)


def read_verified(path: Path, want: Mapping[str, str], limit_bytes: int, what: str) -> bytes:
    """The bytes of ``path``, only when their sha256 is ``want[path.name]``.

    Raises:
        ModelFileError: the digest names no such file, or the bytes differ from it.
    """
    if path.name not in want:
        raise ModelFileError(str(path), f"the digest does not cover {path.name} (only {', '.join(sorted(want))})")
    data = read_bounded(path, limit_bytes, what)
    got = sha256_hex(data)
    if got != want[path.name]:
        raise ModelFileError(str(path), f"sha256 {got[:12]}... differs from the recorded {want[path.name][:12]}... "
                                        "(a damaged or replaced file)")
    return data


def verify_files(folder: Path, want: Mapping[str, str]) -> None:
    """Every covered file present in ``folder`` matches ``want``; ``config.json`` must be present.

    Raises:
        ModelFileError: a missing configuration, an uncovered checkpoint or a differing file.
    """
    for name, limit, what in ((CONFIG, MAX_CONFIG_BYTES, "configuration"),
                              (CHECKPOINT, MAX_CHECKPOINT_BYTES, "weights")):
        path = folder / name
        if name == CHECKPOINT and not path.exists() and name not in want:
            continue  # a configuration-only folder (weights come from --weights)
        read_verified(path, want, limit, what)


def write_digest(folder: Path) -> dict[str, str]:
    """Record the sha256 of the covered files present in ``folder`` in ``digest.json`` (atomically).

    Raises:
        ModelFileError: the folder has no ``config.json``, or a file cannot be read.
    """
    if not (folder / CONFIG).is_file():
        raise ModelFileError(str(folder), f"not a model folder (no {CONFIG})")
    digest = {name: sha256_hex(read_bounded(folder / name, limit, name))
              for name, limit in ((CHECKPOINT, MAX_CHECKPOINT_BYTES), (CONFIG, MAX_CONFIG_BYTES))
              if (folder / name).is_file()}
    write_atomic(folder / DIGEST, json.dumps(digest, indent=1, sort_keys=True) + "\n")
    return digest
