"""SIGTERM and SIGHUP end a campaign like Ctrl-C: workers stopped within seconds, one line, exit 130, and
the same command resumes it."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agrilogic.eval.campaign.signals import Terminated, as_interrupt

ROOT = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_the_signals_raise_an_interrupt_inside_the_block(signum: int) -> None:
    before = signal.getsignal(signum)
    with pytest.raises(Terminated) as err, as_interrupt():
        os.kill(os.getpid(), signum)
        time.sleep(5)  # the handler runs at the next bytecode
    assert isinstance(err.value, KeyboardInterrupt) and err.value.signum == signum
    assert str(err.value) == signal.Signals(signum).name
    assert signal.getsignal(signum) == before  # restored


def children(pid: int) -> set[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    out = set()
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.add(int(entry.name))
    return out


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP], ids=["SIGTERM", "SIGHUP"])
def test_a_signal_stops_a_parallel_campaign_and_its_workers_and_it_resumes(tmp_path: Path, signum: int) -> None:
    pytest.importorskip("mujoco")
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "agrilogic", "campaign", "--trials", "6", "--planner", "rules",
           "--perception", "noise:mild", "--mix", "ripe_free=3,dense_unripe=3", "--width", "160", "--height",
           "90", "--arms", "proxy", "--jobs", "2", "--no-progress", "--out", str(out)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "MUJOCO_GL": "egl"})
    deadline = time.monotonic() + 120
    workers: set[int] = set()
    while time.monotonic() < deadline and proc.poll() is None:
        workers = children(proc.pid)
        if len(workers) >= 2 and (out / "campaign.json").exists():  # the pool's workers are up
            break
        time.sleep(0.2)
    assert proc.poll() is None, proc.communicate()
    time.sleep(1.0)
    workers = children(proc.pid)
    sent = time.monotonic()
    proc.send_signal(signum)
    try:
        stdout, stderr = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    assert proc.returncode == 130, stderr
    lines = [line for line in stderr.splitlines() if line.strip()]
    name = signal.Signals(signum).name
    assert len(lines) == 1 and f"campaign stopped by {name}" in lines[0] and "run the same command again" in lines[0]
    while time.monotonic() < sent + 10 and any(alive(p) for p in workers):
        time.sleep(0.2)
    assert not [p for p in workers if alive(p)], "the workers outlived the campaign by more than 10 s"
    log = out / "trials.jsonl"
    kept = log.read_text(encoding="utf-8").splitlines() if log.exists() else []
    assert len(kept) < 6  # stopped before the end
    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env={**os.environ, "MUJOCO_GL": "egl"},
                           timeout=300)
    assert again.returncode == 0, again.stderr
    records = [json.loads(line) for line in log.read_text(encoding="utf-8").splitlines()]
    assert sorted(r["trial_id"] for r in records) == sorted({r["trial_id"] for r in records})  # no repeats
    assert len(records) == 6 and all(line in log.read_text(encoding="utf-8") for line in kept)
