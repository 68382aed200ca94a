"""Put a trained scene-graph model inside the package (``perception/shipped/NAME/``).

Usage: ``.venv/bin/python scripts/ship_model.py RUN_DIR --eval EVAL_JSON [--name sim-motifs]``

Writes ``checkpoint.pt`` (the model's weights, packed by ``perception.model.packing``: large
matrices in int8 with per-row scales, the rest in fp16; no optimizer state; the one binary the
repository holds, at most 25 MB), ``config.json`` (the run's configuration plus the sha256 of
``checkpoint.pt``, which ``perception.shipped`` checks before loading) and ``eval.json`` (the
``agrilogic sgg eval --json`` output behind its BENCHMARKS.md numbers: evaluate the shipped
folder itself, ``--checkpoint perception/shipped/NAME``, then run this again with that output). Ship only a model
trained on the project's own simulated canopies, and replace it only with a better-measured one.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

LIMIT_BYTES = 25 * 1024 * 1024


def main(argv: list[str] | None = None) -> int:
    import torch

    from perception.model.packing import pack_state
    from perception.shipped import CHECKPOINT, CONFIG, EVAL, SHIPPED_DIR, sha256_of

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="training run folder (config.json + checkpoint.pt)")
    ap.add_argument("--eval", required=True, help="the model's 'agrilogic sgg eval --json' output")
    ap.add_argument("--name", default="sim-motifs")
    args = ap.parse_args(argv)
    run = Path(args.run)
    state = torch.load(run / CHECKPOINT, map_location="cpu", weights_only=False)
    meta = json.loads((run / CONFIG).read_text(encoding="utf-8"))
    out = SHIPPED_DIR / args.name
    out.mkdir(parents=True, exist_ok=True)
    torch.save({**pack_state(state["model"]), "step": int(state["step"])}, out / CHECKPOINT)
    size = (out / CHECKPOINT).stat().st_size
    if size > LIMIT_BYTES:
        print(f"ship_model: {out / CHECKPOINT} is {size / 2**20:.1f} MB, over the 25 MB limit", file=sys.stderr)
        return 2
    meta["sha256"] = sha256_of(out / CHECKPOINT)
    meta["dtype"] = "int8 rows + float16"
    meta["trained_steps"] = int(state["step"])
    (out / CONFIG).write_text(json.dumps(meta, indent=1) + "\n", encoding="utf-8")
    shutil.copyfile(args.eval, out / EVAL)
    print(f"{out}: {size / 2**20:.1f} MB, sha256 {meta['sha256']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
