"""Benchmark: the input bounds at their edges (issue #31 item 9): a 100 MB stdin, an endless file, the largest
accepted image and a size past it.

Every case is one ``agrilogic`` command in a fresh process, timed on the wall clock with its own CPU time and
peak resident memory (``os.wait4``), so what is measured is what a user waits for and what the machine must
hold:

* ``check FIG4 -`` with 100 MB on stdin (refused one byte past ``jsonio.MAX_INPUT_BYTES``), with the largest
  accepted stdin (a plan padded with spaces to just under the bound, read, parsed and checked), and
  ``facts /dev/zero`` (refused at the bound);
* ``sgg predict`` on the largest accepted image (``image_io.MAX_IMAGE_PIXELS``: a 4096 x 4096 PNG and JPEG of
  noise), on a 45-byte PNG whose header declares 20000 x 20000 px (IHDR and IEND only; refused from the
  header), and, in-process, ``read_rgb`` and ``load_depth_image`` of the largest accepted RGB and 16-bit depth PNG.

Run:  .venv/bin/python benchmarks/bench_input_bounds.py [--skip-predict] [--repeats 3] [--only TEXT]
"""

from __future__ import annotations

import argparse
import os
import platform
import struct
import subprocess
import sys
import tempfile
import time
import tracemalloc
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import cpu_name  # noqa: E402

from agrilogic import jsonio  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FIG4 = ROOT / "examples" / "fig4_leaf_occlusion.json"
FIG4_PLAN = ROOT / "examples" / "fig4_leaf_occlusion.plan.json"


def run(argv: Sequence[str], stdin_path: Path | None = None) -> tuple[float, float, float, int, str]:
    """(wall s, CPU s, peak RSS MB, exit code, last stderr line) of one ``agrilogic`` process."""
    cmd = [sys.executable, "-m", "agrilogic", *argv]
    with open(stdin_path or os.devnull, "rb") as fin, tempfile.TemporaryFile() as ferr:
        t0 = time.perf_counter()
        proc = subprocess.Popen(cmd, cwd=ROOT, stdin=fin, stdout=subprocess.DEVNULL, stderr=ferr,
                                env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")})
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        ferr.seek(0)
        lines = [line for line in ferr.read().decode("utf-8", "replace").splitlines() if line.strip()]
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024, proc.returncode, (lines or [""])[-1]


def _png_header_only(width: int, height: int) -> bytes:
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    chunks = [struct.pack(">I", len(b)) + k + b + struct.pack(">I", zlib.crc32(k + b) & 0xFFFFFFFF)
              for k, b in ((b"IHDR", ihdr), (b"IEND", b""))]
    return b"\x89PNG\r\n\x1a\n" + b"".join(chunks)


def _files(tmp: Path) -> dict[str, Path]:
    import numpy as np
    from PIL import Image

    from perception.image_io import MAX_IMAGE_PIXELS

    side = int(MAX_IMAGE_PIXELS ** 0.5)
    rng = np.random.default_rng(0)
    noise = rng.integers(0, 256, (side, side, 3), dtype=np.uint8)
    files = {"png": tmp / "largest.png", "jpeg": tmp / "largest.jpg", "depth": tmp / "depth.png",
             "bomb": tmp / "declared_20000.png", "stdin_100mb": tmp / "stdin_100mb", "stdin_cap": tmp / "stdin_cap"}
    Image.fromarray(noise).save(files["png"], format="PNG", compress_level=1)
    Image.fromarray(noise).save(files["jpeg"], format="JPEG", quality=90)
    Image.fromarray(rng.integers(300, 5000, (side, side), dtype=np.uint16)).save(files["depth"], format="PNG")
    files["bomb"].write_bytes(_png_header_only(20000, 20000))
    with open(files["stdin_100mb"], "wb") as f:  # 100 MB of one JSON array of spaces
        f.write(b"[")
        block = b" " * (1 << 20)
        for _ in range(100):
            f.write(block)
        f.write(b"]")
    plan = FIG4_PLAN.read_bytes().rstrip()
    pad = jsonio.MAX_INPUT_BYTES - len(plan)
    files["stdin_cap"].write_bytes(plan[:-1] + b" " * pad + b"}")  # the valid plan, padded to the bound
    assert files["stdin_cap"].stat().st_size == jsonio.MAX_INPUT_BYTES
    return files


def _in_process(label: str, fn: Callable[[], Any], repeats: int) -> str:
    walls = []
    peak = 0
    for _ in range(repeats):
        tracemalloc.start()
        t0 = time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
        peak = max(peak, tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    return f"| {label} | in-process | {min(walls):.3f} | – | {peak / 2**20:.0f} (traced) | 0 | read |"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="runs per case; the fastest wall time is shown")
    ap.add_argument("--skip-predict", action="store_true", help="leave out the sgg predict cases (torch)")
    ap.add_argument("--only", default="", metavar="TEXT", help="run only the process cases whose label holds TEXT")
    args = ap.parse_args()
    from motion.depth import load_depth_image
    from perception.image_io import MAX_IMAGE_PIXELS, read_rgb

    print(f"# input bounds, {cpu_name()}, {platform.machine()} python {platform.python_version()}, "
          f"load {os.getloadavg()[0]:.2f}, MAX_INPUT_BYTES {jsonio.MAX_INPUT_BYTES:,}, "
          f"MAX_IMAGE_PIXELS {MAX_IMAGE_PIXELS:,}")
    print("| case | how | wall s | CPU s | peak MB | exit | says |")
    print("|---|---|---:|---:|---:|---:|---|")
    with tempfile.TemporaryDirectory() as tmp_name:
        files = _files(Path(tmp_name))
        cases: list[tuple[str, list[str], Path | None]] = [
            ("check FIG4 - < 100 MB", ["check", str(FIG4), "-"], files["stdin_100mb"]),
            (f"check FIG4 - < {jsonio.MAX_INPUT_BYTES:,} B plan (the bound)", ["check", str(FIG4), "-"],
             files["stdin_cap"]),
            ("check FIG4 FIG4_PLAN (no padding, for comparison)", ["check", str(FIG4), str(FIG4_PLAN)], None),
            ("facts /dev/zero", ["facts", "/dev/zero"], None),
        ]
        if not args.skip_predict:
            cases += [
                ("sgg predict 4096 x 4096 PNG (largest accepted)", ["sgg", "predict", str(files["png"])], None),
                ("sgg predict 4096 x 4096 JPEG (largest accepted)", ["sgg", "predict", str(files["jpeg"])], None),
                ("sgg predict 45-byte PNG declaring 20000 x 20000", ["sgg", "predict", str(files["bomb"])], None),
            ]
        for label, argv, stdin_path in [c for c in cases if args.only in c[0]]:
            best: tuple[float, float, float, int, str] | None = None
            for _ in range(args.repeats):
                res = run(argv, stdin_path)
                best = res if best is None or res[0] < best[0] else best
            assert best is not None
            wall, cpu, rss, code, says = best
            says = says.replace(tmp_name, "TMP").replace("|", "/")[:90]
            print(f"| {label} | process | {wall:.2f} | {cpu:.2f} | {rss:.0f} | {code} | {says} |", flush=True)
        if args.only:
            return 0
        print(_in_process("read_rgb 4096 x 4096 PNG", lambda: read_rgb(files["png"]), args.repeats))
        print(_in_process("read_rgb 4096 x 4096 JPEG", lambda: read_rgb(files["jpeg"]), args.repeats))
        print(_in_process("load_depth_image 4096 x 4096 16-bit PNG", lambda: load_depth_image(files["depth"]),
                          args.repeats))
        sizes = {k: files[k].stat().st_size for k in ("png", "jpeg", "depth", "bomb")}
        print(f"\nfiles: {', '.join(f'{k} {v:,} B' for k, v in sizes.items())}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
