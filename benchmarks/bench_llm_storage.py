"""Benchmark: how much a large model answer is amplified in what ``plan --planner llm`` writes.

A loopback OpenAI-compatible server answers every attempt with the same JSON plan whose one
evidence token is ``--mb`` MB long (under the 8 MiB response cap): the verifier rejects it, the
loop repairs ``--max-repairs`` times. Measured, in a subprocess of the real command
(``plan FIG4 --planner llm --llm-url URL --json --log LOG``): the bytes of standard output and of
the log line, their ratio to the answer, the wall time and the child's peak RSS.
``--root DIR`` runs another checkout (e.g. a git worktree of an older commit) with this venv.

Run:  .venv/bin/python benchmarks/bench_llm_storage.py [--mb 7] [--max-repairs 3] [--root DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import cpu_name  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def answer(mb: float) -> bytes:
    """A chat-completion envelope whose content is a plan with one ``mb``-MB evidence token."""
    token = "x" * int(mb * 1e6)
    plan = {"task": "harvest", "target_id": 1, "cooperation": False,
            "actions": [{"primitive": "approach", "arm": "primary", "object_id": 1}],
            "evidence": {"attributes": [[1, token]], "relations": []}}
    return json.dumps({"choices": [{"message": {"role": "assistant", "content": json.dumps(plan)},
                                    "finish_reason": "stop"}]}).encode()


def serve(body: bytes) -> ThreadingHTTPServer:
    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def log_message(self, *args: Any) -> None:
            pass

        def do_POST(self) -> None:
            self.close_connection = True
            self.rfile.read(int(self.headers["Content-Length"]))
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

    server = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    server.daemon_threads = True
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mb", type=float, default=7.0, help="size of the model's answer [MB] (7)")
    ap.add_argument("--max-repairs", type=int, default=3)
    ap.add_argument("--root", type=Path, default=ROOT, help="checkout to run (default: this one)")
    args = ap.parse_args()
    body = answer(args.mb)
    server = serve(body)
    url = f"http://127.0.0.1:{server.server_address[1]}/v1"
    env = {**os.environ, "PYTHONPATH": str(args.root.resolve())}
    with tempfile.TemporaryDirectory() as tmp:
        log = Path(tmp) / "log.jsonl"
        start = time.perf_counter()
        res = subprocess.run(
            [sys.executable, "-m", "agrilogic", "plan", "examples/fig4_leaf_occlusion.json", "--planner", "llm",
             "--llm-url", url, "--max-repairs", str(args.max_repairs), "--json", "--log", str(log)],
            cwd=args.root, env=env, capture_output=True, check=False, timeout=1200)
        wall_s = time.perf_counter() - start
        log_bytes = log.stat().st_size if log.exists() else 0
    server.shutdown()
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    content = len(json.loads(body)["choices"][0]["message"]["content"])
    out = len(res.stdout)
    print(f"# {platform.node()} ({cpu_name()}, {os.cpu_count()} CPUs), root {args.root}, exit {res.returncode}")
    if res.stderr:
        print("# stderr: " + res.stderr.decode("utf-8", "replace").strip().splitlines()[-1][:200])
    print("| answer MB | attempts | plan --json MB | × answer | --log MB | × answer | wall s | peak RSS MB |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    print(f"| {content / 1e6:.1f} | {args.max_repairs + 1} | {out / 1e6:.1f} | {out / content:.1f} | "
          f"{log_bytes / 1e6:.1f} | {log_bytes / content:.1f} | {wall_s:.1f} | {peak_mb:.0f} |")


if __name__ == "__main__":
    main()
