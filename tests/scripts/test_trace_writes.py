"""scripts/trace_writes.py: the paths a traced run wrote, from strace output (a recorded excerpt, and a
live trace where strace is installed)."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _load() -> ModuleType:
    spec = importlib.util.spec_from_file_location("trace_writes", ROOT / "scripts" / "trace_writes.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


TW = _load()
TRACE = """\
100 openat(AT_FDCWD</w>, "out/a.json", O_WRONLY|O_CREAT|O_TRUNC|O_CLOEXEC, 0666) = 3</w/out/a.json>
100 openat(AT_FDCWD</w>, "/etc/hosts", O_RDONLY|O_CLOEXEC) = 3</etc/hosts>
100 openat(AT_FDCWD</w>, "/nowhere/x", O_WRONLY|O_CREAT, 0666) = -1 ENOENT (No such file or directory)
100 mkdir("runs", 0777)                  = 0
100 vfork( <unfinished ...>
101 chdir("/pkg")                     = 0
100 <... vfork resumed>)              = 101
101 rename("RESULTS.md.tmp", "RESULTS.md") = 0
100 chdir("sub")                     = 0
100 unlink("old.txt")                = 0
"""


def test_writes_are_resolved_against_each_process_directory() -> None:
    paths = TW.writes(TRACE, Path("/w"))
    assert paths == ["/w/out/a.json", "/w/runs", "/pkg/RESULTS.md.tmp", "/pkg/RESULTS.md", "/w/sub/old.txt"]
    assert TW.outside(paths, [Path("/w")]) == ["/pkg/RESULTS.md.tmp", "/pkg/RESULTS.md"]


@pytest.mark.skipif(shutil.which("strace") is None, reason="strace is not installed")
def test_a_live_trace_finds_a_write_outside(tmp_path: Path) -> None:
    work, elsewhere = tmp_path / "work", tmp_path / "elsewhere"
    work.mkdir()
    elsewhere.mkdir()
    code = (f"import subprocess; open('in.txt', 'w').write('x'); "
            f"subprocess.run(['touch', 'out.txt'], cwd={str(elsewhere)!r}, check=True)")
    trace = tmp_path / "trace.txt"
    subprocess.run(["strace", "-f", "-qq", "-y", "-e", f"trace={TW.SYSCALLS}", "-o", str(trace), sys.executable,
                    "-c", code], cwd=work, check=True, timeout=60)
    bad = TW.outside(TW.writes(trace.read_text(), work), [work])
    assert str(elsewhere.resolve() / "out.txt") in bad
    assert str(work.resolve() / "in.txt") not in bad
