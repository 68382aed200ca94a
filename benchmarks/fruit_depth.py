"""How far from the truth a fruit is placed, by visible fraction (issue #27): the box median alone
against ``motion/depth.py:scene_depths`` (a fruit whose box a nearer object fills is looked for
behind it).

On the frames that ``benchmarks/sgg_relations.py collect`` kept (``gt.json`` and ``depth.npy`` of
each), every ground-truth fruit's depth from its own visible box is compared with its true centre
depth, once with :func:`motion.depth.box_depth` (what the motion layer placed it with before) and
once with :func:`motion.depth.scene_depths` (the scene's other objects' boxes beside it), per
visible-fraction band.

Usage (from the repository root):

  python benchmarks/fruit_depth.py DATA [DATA ...]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

BANDS = ((0.0, 0.25), (0.25, 0.5), (0.5, 1.0))
FAR_OFF_M = 0.03  # an error beyond this puts the approach on another organ (a fruit's radius is 1.8-4 cm)


def errors(folders: list[Path]) -> np.ndarray:
    """(N, 3): visible fraction, |box median - truth| [m], |scene_depths - truth| [m] of every fruit."""
    from motion.depth import box_depth, scene_depths

    rows = []
    for folder in folders:
        gt = json.loads((folder / "gt.json").read_text(encoding="utf-8"))
        depth = np.load(folder / "depth.npy", allow_pickle=False)
        objects = gt["objects"]
        boxes = [(float(o["bbox"][0]), float(o["bbox"][1]), float(o["bbox"][2]), float(o["bbox"][3])) for o in objects]
        placed = scene_depths(depth, boxes, [str(o["class"]) for o in objects])
        for o, box, z in zip(objects, boxes, placed, strict=True):
            if o["class"] == "fruit":
                truth = float(o["depth"])
                rows.append((float(o["visible_fraction"]), abs(box_depth(depth, box, "fruit") - truth), abs(z - truth)))
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def table(rows: np.ndarray) -> str:
    out = ["| visible fraction | fruits | mean error, box median | scene_depths | errors > 3 cm | placed otherwise |",
           "|---|---:|---:|---:|---:|---:|"]
    for lo, hi in BANDS:
        m = (rows[:, 0] >= lo) & ((rows[:, 0] < hi) if hi < 1.0 else (rows[:, 0] <= hi))
        if not m.any():
            out.append(f"| {lo:g}–{hi:g} | 0 | – | – | – | – |")
            continue
        old, new = rows[m, 1], rows[m, 2]
        moved = int((np.abs(old - new) > 1e-9).sum())
        out.append(f"| {lo:g}–{hi:g} | {int(m.sum())} | {old.mean():.3f} m | {new.mean():.3f} m | "
                   f"{int((old > FAR_OFF_M).sum())} → {int((new > FAR_OFF_M).sum())} | {moved} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", type=Path, nargs="+", help="folders from sgg_relations.py collect")
    args = ap.parse_args(argv)
    folders = sorted(f for d in args.data if d.is_dir() for f in d.iterdir()
                     if (f / "gt.json").is_file() and (f / "depth.npy").is_file())
    if not folders:
        ap.error("no collected frames (gt.json + depth.npy) under " + ", ".join(map(str, args.data)))
    try:
        rows = errors(folders)
    except (OSError, ValueError, KeyError, TypeError, IndexError) as exc:  # a broken gt.json or depth.npy
        print(f"fruit_depth.py: unreadable collected frame ({type(exc).__name__}: {' '.join(str(exc).split())})",
              file=sys.stderr)
        return 2
    print(f"{len(folders)} frames")
    print(table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
